"""GeoPackages of a building, read back by GDAL (pyogrio): layers, CRS, counts and fields."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
import shapely
from pyproj import CRS

from storage.extras import MissingExtraError
from storage.gpkg import write_gpkg
from storage.imdf import load_building, write_imdf
from storage.repository import Repository
from tests.storage.imdf_rules import read_archive
from tests.storage.test_imdf import stock_building
from w2m_core.errors import InvalidInputError
from w2m_core.planfile import footprint_walls

pyogrio = pytest.importorskip("pyogrio", reason="pyogrio (GDAL) writes and reads the GeoPackage")

LAYERS = ["units", "doors", "furniture", "walls"]
FIELDS = [
    "id",
    "room_key",
    "site",
    "building",
    "kind",
    "version",
    "model_version",
    "confidence",
    "plan_feature",
]


@pytest.fixture
def building(repo: Repository) -> Repository:
    stock_building(repo)
    return repo


def _layer(path: Path, layer: str) -> tuple[dict[str, Any], dict[str, list[Any]], list[Any]]:
    """GDAL's view of a layer: its metadata, its columns by field name and its shapely geometries."""
    meta, _, wkb, fields = pyogrio.raw.read(path, layer=layer)
    cols = {name: list(values) for name, values in zip(meta["fields"], fields, strict=True)}
    return meta, cols, list(shapely.from_wkb(wkb))


def test_layers_crs_and_counts_equal_the_database(building: Repository, tmp_path: Path) -> None:
    path = tmp_path / "HB.gpkg"
    summary = write_gpkg(load_building(building, "HB"), path)
    assert [list(x) for x in pyogrio.list_layers(path)] == [
        ["units", "Polygon"],
        ["doors", "LineString"],
        ["furniture", "Polygon"],
        ["walls", "LineString"],
    ]
    plans = [s for s in (building.current_plan(k) for k in ("a", "b")) if s is not None]
    want = {
        "units": len(plans),
        "doors": sum(len(s.plan.doors) for s in plans),
        "furniture": sum(len(s.plan.furniture.geoms) for s in plans),
        "walls": sum(len(footprint_walls(s.plan.footprint, s.plan.doors)) for s in plans),
    }
    assert want == {"units": 2, "doors": 3, "furniture": 2, "walls": 6 + 5}
    assert dict(summary.counts) == want
    assert [r.room_key for r in summary.left_out] == ["c", "d"]
    for layer in LAYERS:
        meta, cols, geoms = _layer(path, layer)
        assert CRS.from_user_input(meta["crs"]) == CRS.from_epsg(4326)
        assert list(meta["fields"]) == FIELDS
        assert len(geoms) == want[layer] == pyogrio.read_info(path, layer=layer)["features"]
        assert set(cols["room_key"]) == {"a", "b"} and set(cols["building"]) == {"HB"}
        for key, version, model, conf in zip(
            cols["room_key"], cols["version"], cols["model_version"], cols["confidence"], strict=True
        ):
            stored = building.current_plan(key)
            assert stored is not None and version == stored.version and model == stored.summary.model_version
            assert conf == pytest.approx(0.7 if key == "a" else 0.9)
        assert all(8.54 < g.centroid.x < 8.55 and 47.37 < g.centroid.y < 47.38 for g in geoms)  # lon/lat


def test_ids_and_geometry_match_the_imdf_export(building: Repository, tmp_path: Path) -> None:
    export = load_building(building, "HB")
    write_gpkg(export, tmp_path / "HB.gpkg")
    write_imdf(export, tmp_path / "HB.zip")
    files = read_archive(tmp_path / "HB.zip")
    for layer, ftype in (("units", "unit"), ("doors", "opening"), ("furniture", "fixture")):
        _, cols, geoms = _layer(tmp_path / "HB.gpkg", layer)
        feats = files[f"{ftype}.geojson"]["features"]
        assert cols["id"] == [f["id"] for f in feats]
        for g, f in zip(geoms, feats, strict=True):
            assert g.equals_exact(shapely.geometry.shape(f["geometry"]), 1e-9)
    _, walls, _ = _layer(tmp_path / "HB.gpkg", "walls")
    assert len(set(walls["id"])) == len(walls["id"]) and not set(walls["id"]) & set(cols["id"])


def test_without_pyogrio_the_error_names_the_gis_extra(
    building: Repository, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    export = load_building(building, "HB")
    monkeypatch.setitem(sys.modules, "pyogrio", None)
    out = tmp_path / "out"
    with pytest.raises(MissingExtraError, match=r"pip install 'walk2map\[gis\]'"):
        write_gpkg(export, out / "HB.gpkg")
    assert not out.exists()


def test_out_must_be_a_gpkg_file(building: Repository, tmp_path: Path) -> None:
    export = load_building(building, "HB")
    with pytest.raises(InvalidInputError, match="is a folder"):
        write_gpkg(export, tmp_path)
    with pytest.raises(InvalidInputError, match=r"must end in \.gpkg"):
        write_gpkg(export, tmp_path / "HB.sqlite")
