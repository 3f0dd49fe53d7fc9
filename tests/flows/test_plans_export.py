"""``w2m plans export``: WGS84 by default where the room is georeferenced, marked local metres otherwise."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pyproj import CRS
from typer.testing import CliRunner

from flows.cli import app
from storage.repository import Repository
from tests.storage.helpers import box_plan, ingest_walk
from w2m_core.geo import Georeference
from w2m_core.planfile import read_plan_geojson

pyogrio = pytest.importorskip("pyogrio", reason="pyogrio (GDAL) is the independent reader of the exports")
runner = CliRunner()


@pytest.fixture
def stored_rooms(w2m_env: Path) -> None:
    with Repository.open() as repo:
        repo.ensure_room("geo", Georeference(8.5417, 47.3769))
        repo.ensure_room("plain")
        for room in ("geo", "plain"):
            repo.save_plan(room, box_plan(6, 5), walk_ids=[ingest_walk(repo, room)], param_hash="p")


@pytest.mark.usefixtures("stored_rooms")
def test_export_defaults_to_wgs84_or_marked_local_metres(tmp_path: Path) -> None:
    geo, plain = tmp_path / "geo.geojson", tmp_path / "plain.geojson"
    r = runner.invoke(app, ["plans", "export", "geo", "--out", str(geo)])
    assert r.exit_code == 0, r.output
    assert "EPSG:4326" in r.output
    assert CRS.from_user_input(pyogrio.read_info(geo)["crs"]) == CRS.from_epsg(4326)
    r = runner.invoke(app, ["plans", "export", "plain", "--out", str(plain)])
    assert r.exit_code == 0, r.output
    assert "local room metres" in r.output and "no georeference" in r.output
    crs = CRS.from_user_input(pyogrio.read_info(plain)["crs"])
    assert not crs.is_geographic and crs.axis_info[0].unit_name == "metre"
    info = pyogrio.read_info(plain)
    assert info["features"] == 1 + 1 + 1 + 5  # footprint, door, furniture, walls
    assert read_plan_geojson(plain, strict=True).footprint.area == pytest.approx(30.0, abs=0.01)
    r = runner.invoke(app, ["plans", "export", "geo", "--out", str(tmp_path / "l.geojson"), "--crs", "local"])
    assert r.exit_code == 0 and "local room metres" in r.output and "no georeference" not in r.output
    assert "ENGCRS" in json.loads((tmp_path / "l.geojson").read_text())["crs"]["properties"]["name"]


@pytest.mark.usefixtures("stored_rooms")
def test_export_refuses_an_unknown_crs(tmp_path: Path) -> None:
    r = runner.invoke(app, ["plans", "export", "geo", "--out", str(tmp_path / "x.geojson"), "--crs", "utm"])
    assert r.exit_code == 2 and "crs='utm'" in r.output
    assert not (tmp_path / "x.geojson").exists()
