"""The viewer's JSON API in-process (Starlette TestClient) on a hand-made database with known answers."""

from __future__ import annotations

import dataclasses
import re
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
import pytest
from starlette.exceptions import StarletteDeprecationWarning
from typer.testing import CliRunner

from flows.viewer import create_app
from flows.viewer.app import STATIC_DIR, InvalidTileUrlError
from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.migrate import upgrade
from storage.repository import Repository
from tests.storage.helpers import KEY, box_plan, ingest_walk
from w2m_core.geo import Georeference
from w2m_core.types import RoomRegistration

with warnings.catch_warnings():  # Starlette 1.x would rather see httpx2 under its test client; httpx works
    warnings.simplefilter("ignore", StarletteDeprecationWarning)
    from starlette.testclient import TestClient

ODD = 'hq/1 <b>&"x"?#%..'
"""A room key with every character that could break a URL or a page."""
SITE, BUILDING = "Campus", "HQ/Main"
LON, LAT = 8.5417, 47.3769


def enc(s: str) -> str:
    return quote(s, safe="").replace(".", "%2E")


@pytest.fixture(scope="module")
def repo(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Repository]:
    """Room ODD (georeferenced, in SITE/BUILDING): v1 a 5 x 4 m box with 1 door, v2 a 6 x 4 m box
    with 2 doors from two walks, the second not fused. Room "plain": no building, local frame."""
    tmp = tmp_path_factory.mktemp("viewer-api")
    engine = make_engine(f"sqlite:///{tmp / 'w2m.db'}")
    upgrade(engine)
    r = Repository(engine, LocalBlobStore(tmp / "blobs"), KEY)
    r.ensure_room(ODD, Georeference(LON, LAT, 0.0), site=SITE, building=BUILDING)
    w1 = ingest_walk(r, ODD, salt="1")
    r.save_plan(ODD, box_plan(5, 4, n_doors=1), walk_ids=[w1], param_hash="p")
    w2 = ingest_walk(r, ODD, salt="2")
    reg = RoomRegistration(np.array([1.0, 0.4]), np.array([np.inf, 0.01]), np.array([True, False]))
    v2 = dataclasses.replace(box_plan(6, 4, n_doors=2, n_walks=2), registration=reg)
    r.save_plan(ODD, v2, walk_ids=[w1, w2], param_hash="p")
    r.ensure_room("plain")
    r.save_plan("plain", box_plan(6, 5, n_doors=2), walk_ids=[ingest_walk(r, "plain")], param_hash="p")
    yield r
    r.close()


@pytest.fixture(scope="module")
def client(repo: Repository) -> TestClient:
    return TestClient(create_app(repo))


def positions(geom: dict[str, Any]) -> np.ndarray:
    return np.array(re.findall(r"-?\d+\.\d+", str(geom["coordinates"])), dtype=float).reshape(-1, 2)


def test_rooms_are_listed_by_key_with_their_building_and_current_plan(client: TestClient) -> None:
    rooms = client.get("/api/rooms").json()["rooms"]
    assert [r["room_key"] for r in rooms] == [ODD, "plain"]
    odd, plain = rooms
    assert (odd["site"], odd["building"], odd["georeferenced"]) == (SITE, BUILDING, True)
    assert (plain["site"], plain["building"], plain["georeferenced"]) == (None, None, False)
    assert odd["current"]["version"] == 2 and odd["current"]["n_doors"] == 2
    assert odd["current"]["n_walks_fused"] == 1 and odd["current"]["area_m2"] == pytest.approx(24.0)
    keys = lambda url: [r["room_key"] for r in client.get(url).json()["rooms"]]  # noqa: E731
    assert keys("/api/rooms?building=") == ["plain"]  # building= empty: rooms in no building
    assert keys(f"/api/rooms?site={SITE}&building={enc(BUILDING)}") == [ODD]
    assert keys("/api/rooms?q=hq%2F") == [ODD]
    assert keys("/api/rooms?q=nothing+like+it") == []


def test_buildings_count_rooms_and_the_ones_in_no_building(client: TestClient) -> None:
    assert client.get("/api/buildings").json() == {
        "buildings": [{"site": SITE, "building": BUILDING, "n_rooms": 1, "n_georeferenced": 1}],
        "n_rooms_without_building": 1,
    }


def test_a_room_with_odd_characters_and_its_versions(client: TestClient) -> None:
    body = client.get(f"/api/rooms/{enc(ODD)}").json()
    assert body["room"]["room_key"] == ODD
    assert [(v["version"], v["n_walks"], v["n_walks_fused"], v["n_doors"]) for v in body["versions"]] == [
        (1, 1, 1, 1),
        (2, 2, 1, 2),
    ]
    assert body["n_walks"] == 2


def test_a_plan_is_wgs84_near_the_anchor_with_its_walks_fused_or_not(client: TestClient) -> None:
    doc = client.get(f"/api/rooms/{enc(ODD)}/plan").json()
    p = doc["properties"]
    assert (p["crs"], p["version"], p["n_doors"], p["n_furniture"], p["n_walks_fused"]) == (
        "EPSG:4326",
        2,
        2,
        1,
        1,
    )
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("door") == 2 and kinds.count("furniture") == 1 and kinds.count("walk") == 2
    footprint = next(f for f in doc["features"] if f["properties"]["kind"] == "footprint")
    xy = positions(footprint["geometry"])
    assert np.allclose(xy.min(axis=0), [LON, LAT], atol=1e-6)  # the box's corner is the anchor
    assert np.allclose(
        xy.max(axis=0), [LON + 6 / 75_500, LAT + 4 / 111_200], atol=2e-6
    )  # 6 m east, 4 m north
    assert footprint["id"] == f"{ODD}/v2/footprint-0"
    walks = [f for f in doc["features"] if f["properties"]["kind"] == "walk"]
    fused, left_out = walks
    assert (
        fused["properties"]["fused"]
        and fused["properties"]["placed"]
        and fused["geometry"]["type"] == "LineString"
    )
    assert np.abs(positions(fused["geometry"]) - [LON, LAT]).max() < 1e-3  # metres from the anchor
    assert not left_out["properties"]["fused"] and left_out["geometry"] is None  # not placed in the room
    assert len(left_out["properties"]["shape_m"]) >= 2  # its own shape, to draw apart


def test_an_older_version_and_a_local_room(client: TestClient) -> None:
    v1 = client.get(f"/api/rooms/{enc(ODD)}/plan?version=1").json()["properties"]
    assert (v1["version"], v1["n_doors"], v1["area_m2"]) == (1, 1, pytest.approx(20.0))
    assert v1["walks_not_in_version"] != []  # the second walk came later
    local = client.get("/api/rooms/plain/plan").json()
    footprint = next(f for f in local["features"] if f["properties"]["kind"] == "footprint")
    assert local["properties"]["crs"] == "local"
    assert np.allclose(positions(footprint["geometry"]).max(axis=0), [6.0, 5.0])  # room metres


def test_the_diff_of_two_versions(client: TestClient) -> None:
    d = client.get(f"/api/rooms/{enc(ODD)}/diff?a=1&b=2").json()
    assert d["change"]["area_m2"] == pytest.approx(4.0)
    assert d["change"]["n_doors"] == 1 and d["change"]["n_furniture"] == 0
    assert d["change"]["n_walks"] == 1 and d["change"]["n_walks_fused"] == 0
    assert d["footprint"] == {"iou": 0.8333, "added_m2": 4.0, "removed_m2": 0.0, "centroid_shift_m": 0.5}
    assert [(m["a"], m["b"]) for m in d["doors"]["matched"]] == [(0, 0)]
    assert d["doors"]["added"] == [1] and d["doors"]["removed"] == []
    back = client.get(f"/api/rooms/{enc(ODD)}/diff?a=2&b=1").json()
    assert back["change"]["area_m2"] == pytest.approx(-4.0) and back["doors"]["removed"] == [1]


def test_a_building_gives_its_georeferenced_plans_in_wgs84(client: TestClient) -> None:
    doc = client.get(f"/api/buildings/{enc(SITE)}/{enc(BUILDING)}/plans").json()
    assert doc["properties"]["rooms"][0]["room_key"] == ODD
    assert doc["properties"]["rooms_local"] == [] and doc["properties"]["crs"] == "EPSG:4326"
    assert {f["properties"]["room_key"] for f in doc["features"]} == {ODD}
    for f in doc["features"]:
        assert np.abs(positions(f["geometry"]) - [LON, LAT]).max() < 1e-3


@pytest.mark.parametrize(
    ("url", "status", "named"),
    [
        ("/api/rooms/nope", 404, "'nope'"),
        ("/api/rooms/nope/plan", 404, "'nope'"),
        (f"/api/rooms/{enc(ODD)}/plan?version=9", 404, "version 9"),
        (f"/api/rooms/{enc(ODD)}/diff?a=1&b=7", 404, "version 7"),
        (f"/api/rooms/{enc(ODD)}/plan?version=abc", 400, "'abc'"),
        (f"/api/rooms/{enc(ODD)}/diff?a=1", 400, "a=N&b=M"),
        (f"/api/rooms/{enc(ODD)}/walls", 404, "/plan and /diff"),
        ("/api/buildings/Campus/Nowhere/plans", 404, "'Nowhere'"),
        ("/api/nothing", 404, "/api/nothing"),
    ],
)
def test_errors_are_json_and_name_what_is_unknown(
    client: TestClient, url: str, status: int, named: str
) -> None:
    r = client.get(url)
    assert r.status_code == status and r.headers["content-type"] == "application/json"
    assert named in r.json()["error"]


def test_nothing_writes_and_the_page_loads_nothing_from_elsewhere(client: TestClient) -> None:
    for method in ("post", "put", "delete", "patch"):
        r = getattr(client, method)("/api/rooms")
        assert r.status_code == 405 and "read-only" in r.json()["error"]
    page = client.get("/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    csp = page.headers["content-security-policy"]
    assert "default-src 'none'" in csp and "img-src 'self' data:;" in csp
    assert client.get("/static/viewer.js").status_code == 200
    for f in STATIC_DIR.iterdir():  # no CDN, no remote font: only the SVG namespace names a URL
        urls = set(re.findall(r"https?://[^\s\"')]+", f.read_text()))
        assert urls <= {"http://www.w3.org/2000/svg"}, (f.name, urls)


def test_the_page_sets_text_from_the_database_as_text_only() -> None:
    js = (STATIC_DIR / "viewer.js").read_text()
    assert "innerHTML" not in js and "insertAdjacentHTML" not in js and "document.write" not in js


def test_a_basemap_only_from_the_operators_tile_url(repo: Repository) -> None:
    tiles = "https://{s}.tile.example.org/{z}/{x}/{y}.png"
    c = TestClient(create_app(repo, tiles_url=tiles))
    assert c.get("/api/config").json()["tiles"] == tiles
    assert "img-src 'self' data: https://*.tile.example.org;" in c.get("/").headers["content-security-policy"]
    assert TestClient(create_app(repo)).get("/api/config").json()["tiles"] is None
    with pytest.raises(InvalidTileUrlError, match=r"\{x\}"):
        create_app(repo, tiles_url="https://tile.example.org/{z}/{y}.png")


def test_only_loopback_host_names_are_answered_when_asked(repo: Repository) -> None:
    app = create_app(repo, allowed_hosts=["127.0.0.1", "localhost"])
    assert TestClient(app, base_url="http://127.0.0.1:8765").get("/api/buildings").status_code == 200
    assert TestClient(app, base_url="http://rebound.example").get("/api/buildings").status_code == 400


def test_serve_refuses_a_missing_database(w2m_env: Path) -> None:
    from flows.cli import app

    result = CliRunner().invoke(app, ["serve", "--port", "8765"])
    assert result.exit_code == 2
    assert "no plan database" in result.output and not (w2m_env / "walk2map.db").exists()


def test_serve_help_names_its_options() -> None:
    from flows.cli import app

    out = CliRunner().invoke(app, ["serve", "--help"]).output
    assert all(o in out for o in ("--host", "--port", "--tiles", "127.0.0.1", "8765"))
