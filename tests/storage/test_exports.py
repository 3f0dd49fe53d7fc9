"""Plan GeoJSON exports of stored plans, read back by an independent reader (GDAL through pyogrio)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import shapely
from pyproj import CRS

from storage.exports import export_crs, plan_geojson, write_stored_geojson
from storage.repository import Repository
from tests.storage.helpers import box_plan, ingest_walk
from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference
from w2m_core.planfile import read_plan_geojson

pyogrio = pytest.importorskip("pyogrio", reason="pyogrio (GDAL) is the independent reader of the exports")

ANCHOR = Georeference(8.5417, 47.3769, heading_deg=30.0)
COUNTS = {"footprint": 1, "door": 2, "furniture": 1, "wall": 6}
"""box_plan(6, 5, n_doors=2): two doors split the bottom wall in three (six walls); one furniture block."""


@pytest.fixture
def rooms(repo: Repository) -> Repository:
    """geo: georeferenced (heading 30 degrees); plain: no georeference. The same 6 x 5 m plan in both."""
    repo.ensure_room("geo", ANCHOR, site="zurich", building="HB")
    repo.ensure_room("plain")
    for room in ("geo", "plain"):
        repo.save_plan(room, box_plan(6, 5, n_doors=2), walk_ids=[ingest_walk(repo, room)], param_hash="p")
    return repo


def _read(path: Path) -> tuple[dict[str, Any], list[str], list[str], list[Any]]:
    """GDAL's view of a file: its metadata, kinds, ids and shapely geometries."""
    meta, _, wkb, fields = pyogrio.raw.read(path)
    names = list(meta["fields"])
    return (
        meta,
        list(fields[names.index("kind")]),
        list(fields[names.index("id")]),
        list(shapely.from_wkb(wkb)),
    )


def _counts(kinds: list[str]) -> dict[str, int]:
    return {k: kinds.count(k) for k in set(kinds)}


def _check_kinds_and_winding(kinds: list[str], geoms: list[Any]) -> None:
    assert _counts(kinds) == COUNTS
    for kind, g in zip(kinds, geoms, strict=True):
        assert g.geom_type == ("Polygon" if kind in ("footprint", "furniture") else "LineString"), kind
        if g.geom_type == "Polygon":
            assert g.exterior.is_ccw and all(not r.is_ccw for r in g.interiors)


def test_a_georeferenced_room_exports_wgs84_by_default(rooms: Repository, tmp_path: Path) -> None:
    info, stored = rooms.get_room("geo"), rooms.current_plan("geo")
    assert stored is not None and export_crs(info) == "EPSG:4326"
    path = write_stored_geojson(stored, info, tmp_path / "geo.geojson")
    meta, kinds, ids, geoms = _read(path)
    assert CRS.from_user_input(meta["crs"]) == CRS.from_epsg(4326)
    _check_kinds_and_winding(kinds, geoms)
    fp = geoms[kinds.index("footprint")]
    assert fp.distance(shapely.Point(ANCHOR.anchor_lon_deg, ANCHOR.anchor_lat_deg)) < 1e-4  # within ~10 m
    expected = ANCHOR.local_to_wgs84(stored.plan.footprint)
    assert fp.symmetric_difference(expected).area < 1e-3 * expected.area
    doc = json.loads(path.read_text())
    assert "crs" not in doc and doc["properties"]["crs"] == "EPSG:4326"
    for f in doc["features"]:
        coords = shapely.get_coordinates(shapely.from_geojson(json.dumps(f["geometry"])))
        assert (coords.round(7) == coords).all()  # 7 decimals, about 1 cm
    assert ids[:2] == ["geo/v1/footprint-0", "geo/v1/door-0"] and len(set(ids)) == len(ids)
    again = write_stored_geojson(stored, info, tmp_path / "again.geojson")
    assert again.read_bytes() == path.read_bytes()  # the same ids (and bytes) on re-export


def test_a_room_without_georeference_exports_marked_local_metres(rooms: Repository, tmp_path: Path) -> None:
    info, stored = rooms.get_room("plain"), rooms.current_plan("plain")
    assert stored is not None and export_crs(info) == "local"
    path = write_stored_geojson(stored, info, tmp_path / "plain.geojson")
    meta, kinds, ids, geoms = _read(path)
    crs = CRS.from_user_input(meta["crs"])
    assert not crs.is_geographic and not crs.is_projected
    assert crs.type_name == "Engineering CRS" and crs.axis_info[0].unit_name == "metre"
    assert "room frame" in crs.name
    _check_kinds_and_winding(kinds, geoms)
    fp = geoms[kinds.index("footprint")]
    assert fp.symmetric_difference(stored.plan.footprint).area < 1e-4  # the room frame, in metres
    assert fp.area == pytest.approx(30.0, abs=0.01)
    assert ids[0] == "plain/v1/footprint-0"
    features = read_plan_geojson(path, strict=True)  # our own reader takes the walls in its stride
    assert len(features.walls) == 6 and len(features.doors) == 2


def test_a_georeferenced_room_still_exports_local_metres_when_asked(rooms: Repository) -> None:
    doc = plan_geojson(rooms.current_plan("geo"), rooms.get_room("geo"), "local")  # type: ignore[arg-type]
    assert "crs" not in doc["properties"] and "ENGCRS" in doc["crs"]["properties"]["name"]
    fp = shapely.from_geojson(json.dumps(doc["features"][0]["geometry"]))
    assert fp.area == pytest.approx(30.0, abs=0.01) and fp.exterior.is_ccw


def test_wgs84_of_a_room_without_georeference_or_an_unknown_crs_is_refused(rooms: Repository) -> None:
    info = rooms.get_room("plain")
    with pytest.raises(InvalidInputError, match="no georeference"):
        export_crs(info, "EPSG:4326")
    with pytest.raises(InvalidInputError, match="crs='EPSG:3857'"):
        export_crs(info, "EPSG:3857")
