"""IMDF archives of a building, checked by the rule set of :mod:`tests.storage.imdf_rules` (from the spec)."""

from __future__ import annotations

import copy
import json
import math
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import shapely
from shapely.geometry import shape

from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.export_files import check_out_path, write_atomic
from storage.exports import plan_geojson
from storage.imdf import (
    BuildingNotFoundError,
    NothingToExportError,
    load_building,
    resolve_building,
    write_imdf,
)
from storage.records import BuildingInfo
from storage.repository import Repository
from tests.storage.helpers import KEY, box_plan, ingest_walk
from tests.storage.imdf_rules import Violation, check_archive, check_files, read_archive
from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference

LAT = 47.3769
DEG_PER_M = 1 / (math.pi / 180 * 6_371_008.8)
"""Degrees of latitude per metre (of longitude: divide by cos(lat))."""
FILES = ["manifest.json", *(f"{t}.geojson" for t in ("venue", "building", "footprint", "level"))]
FILES += [f"{t}.geojson" for t in ("unit", "opening", "fixture", "anchor")]


def stock_building(repo: Repository, site: str = "campus", building: str = "HB") -> None:
    """Rooms a (heading 30 degrees, 2 doors) and b (20 m east, 1 door) georeferenced with plans; c with a
    plan but no georeference; d georeferenced without a plan. One furniture block per plan."""
    east = Georeference(8.5417 + 20 * DEG_PER_M / math.cos(math.radians(LAT)), LAT, 0.0)
    repo.ensure_room("a", Georeference(8.5417, LAT, 30.0), site=site, building=building)
    repo.ensure_room("b", east, site=site, building=building)
    repo.ensure_room("c", site=site, building=building)
    repo.ensure_room("d", Georeference(8.5417, LAT + 20 * DEG_PER_M), site=site, building=building)
    plans = {
        "a": box_plan(6, 5, n_doors=2, confidence=0.7),
        "b": box_plan(4, 4, n_doors=1, confidence=0.9, model_version="test-2"),
        "c": box_plan(),
    }
    for key, plan in plans.items():
        repo.save_plan(key, plan, walk_ids=[ingest_walk(repo, key)], param_hash="p")


@pytest.fixture
def building(repo: Repository) -> Repository:
    stock_building(repo)
    return repo


def _export(repo: Repository, path: Path) -> dict[str, Any]:
    write_imdf(load_building(repo, "HB"), path)
    return read_archive(path)


def _without_known_gap(found: list[Violation]) -> list[Violation]:
    """The violations less the one gap we know of: walk2map has no postal address for the venue."""
    return [
        v
        for v in found
        if not (v.file == "venue.geojson" and v.message.startswith("properties/address_id: None"))
    ]


def test_the_archive_follows_the_imdf_rules(building: Repository, tmp_path: Path) -> None:
    path = tmp_path / "HB.imdf.zip"
    files = _export(building, path)
    assert list(files) == FILES
    found = check_archive(path)
    assert _without_known_gap(found) == []
    assert len(found) == 1  # the venue's address_id is null: IMDF wants an Address walk2map does not have


def test_feature_counts_equal_the_database_and_the_left_out_rooms_are_listed(
    building: Repository, tmp_path: Path
) -> None:
    files = _export(building, tmp_path / "HB.imdf.zip")
    plans = {key: building.current_plan(key) for key in ("a", "b")}
    n = {name.removesuffix(".geojson"): len(doc.get("features", [])) for name, doc in files.items()}
    assert n["unit"] == n["anchor"] == 2
    assert n["opening"] == sum(len(s.plan.doors) for s in plans.values() if s) == 3
    assert n["fixture"] == sum(len(s.plan.furniture.geoms) for s in plans.values() if s) == 2
    assert n["venue"] == n["building"] == n["footprint"] == n["level"] == 1
    manifest = files["manifest.json"]
    left = [(r["room_key"], r["reason"]) for r in manifest["walk2map:left_out"]]
    assert [k for k, _ in left] == ["c", "d"]
    assert "no georeference" in left[0][1] and "no plan" in left[1][1]
    assert [p["room_key"] for p in manifest["walk2map:plans"]] == ["a", "b"]
    (level,) = files["level.geojson"]["features"]
    (bldg,) = files["building.geojson"]["features"]
    assert level["properties"]["ordinal"] == 0 and level["properties"]["building_ids"] == [bldg["id"]]
    assert bldg["properties"]["name"] == {"en": "HB"} and bldg["geometry"] is None
    assert files["venue.geojson"]["features"][0]["properties"]["name"] == {"en": "campus"}


def test_plan_features_carry_confidence_and_model_version(building: Repository, tmp_path: Path) -> None:
    files = _export(building, tmp_path / "HB.imdf.zip")
    assert files["manifest.json"]["extensions"] == ["imdf:extension:walk2map:plan#1.0.0"]
    for ftype in ("unit", "opening", "fixture"):
        for f in files[f"{ftype}.geojson"]["features"]:
            p = f["properties"]
            stored = building.current_plan(p["walk2map:room_key"])
            assert stored is not None
            assert p["walk2map:model_version"] == stored.summary.model_version
            assert p["walk2map:plan_version"] == stored.version
            assert p["walk2map:confidence"] == pytest.approx(0.7 if p["walk2map:room_key"] == "a" else 0.9)
    assert {f["properties"]["walk2map:model_version"] for f in files["unit.geojson"]["features"]} == {
        "test-1",
        "test-2",
    }


def test_units_openings_and_fixtures_are_the_wgs84_plans(building: Repository, tmp_path: Path) -> None:
    files = _export(building, tmp_path / "HB.imdf.zip")
    by_room: dict[str, dict[str, list[Any]]] = {}
    for ftype in ("unit", "opening", "fixture"):
        for f in files[f"{ftype}.geojson"]["features"]:
            by_room.setdefault(f["properties"]["walk2map:room_key"], {}).setdefault(ftype, []).append(f)
    for key, got in by_room.items():
        doc = plan_geojson(building.current_plan(key), building.get_room(key), "EPSG:4326")  # type: ignore[arg-type]
        for ftype, kind in (("unit", "footprint"), ("opening", "door"), ("fixture", "furniture")):
            want = [f["geometry"] for f in doc["features"] if f["properties"]["kind"] == kind]
            assert [f["geometry"] for f in got[ftype]] == want
    units = [shape(f["geometry"]) for f in files["unit.geojson"]["features"]]
    hull = shapely.union_all(units).convex_hull
    for ftype in ("footprint", "level", "venue"):
        assert shape(files[f"{ftype}.geojson"]["features"][0]["geometry"]).equals(hull)


def test_ids_are_stable_uuids_and_a_re_export_is_byte_identical(building: Repository, tmp_path: Path) -> None:
    one, two = tmp_path / "one.zip", tmp_path / "two.zip"
    files = _export(building, one)
    _export(building, two)
    assert one.read_bytes() == two.read_bytes()
    ids = [f["id"] for name, doc in files.items() if name != "manifest.json" for f in doc["features"]]
    assert all(uuid.UUID(i).version == 5 for i in ids) and len(set(ids)) == len(ids)
    # a new version of room a (another model): the same features keep their ids
    building.save_plan(
        "a",
        box_plan(6, 5, n_doors=2, model_version="test-9"),
        walk_ids=[ingest_walk(building, "a", salt="2")],
        param_hash="p",
    )
    again = _export(building, tmp_path / "three.zip")
    assert [f["id"] for name, doc in again.items() if name != "manifest.json" for f in doc["features"]] == ids
    versions = {f["properties"]["walk2map:room_key"]: f["properties"]["walk2map:plan_version"]
                for f in again["unit.geojson"]["features"]}  # fmt: skip
    assert versions == {"a": 2, "b": 1}


# ---------------------------------------------------------------- the rules can fail
@pytest.fixture(scope="module")
def archive_files(sqlite_template: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """One export of :func:`stock_building` (SQLite), shared by the rule-breaking tests."""
    tmp = tmp_path_factory.mktemp("imdf")
    shutil.copy(sqlite_template, tmp / "w2m.db")
    eng = make_engine(f"sqlite:///{tmp / 'w2m.db'}")
    repo = Repository(eng, LocalBlobStore(tmp / "blobs"), KEY)
    stock_building(repo)
    files = _export(repo, tmp / "HB.imdf.zip")
    eng.dispose()
    return files


def _first(files: dict[str, Any], ftype: str) -> dict[str, Any]:
    feature: dict[str, Any] = files[f"{ftype}.geojson"]["features"][0]
    return feature


def _shift(geometry: dict[str, Any], east_m: float = 0.0, north_m: float = 0.0) -> dict[str, Any]:
    d = [east_m * DEG_PER_M / math.cos(math.radians(LAT)), north_m * DEG_PER_M]
    moved = shapely.transform(shape(geometry), lambda xy: xy + d)
    out: dict[str, Any] = json.loads(shapely.to_geojson(moved))
    return out


def _set(ftype: str, key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def mutate(files: dict[str, Any]) -> None:
        _first(files, ftype)["properties"][key] = value

    return mutate


def _move(ftype: str, **offset: float) -> Callable[[dict[str, Any]], None]:
    def mutate(files: dict[str, Any]) -> None:
        f = _first(files, ftype)
        f["geometry"] = _shift(f["geometry"], **offset)

    return mutate


def _reverse_unit_ring(files: dict[str, Any]) -> None:
    ring = _first(files, "unit")["geometry"]["coordinates"][0]
    ring.reverse()


def _duplicate_id(files: dict[str, Any]) -> None:
    _first(files, "fixture")["id"] = _first(files, "unit")["id"]


def _wrong_type(files: dict[str, Any]) -> None:
    _first(files, "fixture")["feature_type"] = "unit"


def _no_manifest(files: dict[str, Any]) -> None:
    del files["manifest.json"]


def _manifest(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def mutate(files: dict[str, Any]) -> None:
        files["manifest.json"][key] = value

    return mutate


def _building_ids(files: dict[str, Any]) -> None:
    _first(files, "level")["properties"]["building_ids"] = [str(uuid.uuid4())]


BREAKS: dict[str, tuple[str, Callable[[dict[str, Any]], None]]] = {
    "no manifest": ("archive.files", _no_manifest),
    "version": ("manifest.version", _manifest("version", "1.0.1")),
    "created": ("manifest.created", _manifest("created", "yesterday")),
    "language": ("manifest.language", _manifest("language", "English!")),
    "extension id": ("manifest.extensions", _manifest("extensions", ["walk2map"])),
    "unit category": ("feature.schema", _set("unit", "category", "bedroom")),
    "labels": ("feature.schema", _set("unit", "name", "a")),
    "missing key": ("feature.schema", lambda f: _first(f, "opening")["properties"].pop("door")),
    "display point type": ("feature.schema", _set("fixture", "display_point", [8.5, 47.3])),
    "geometry type": ("feature.schema", lambda f: _first(f, "opening").update(geometry=_first(f, "anchor")["geometry"])),
    "feature_type": ("feature.type", _wrong_type),
    "undeclared property": ("feature.extension", _set("unit", "confidence", 0.5)),
    "duplicate id": ("id.unique", _duplicate_id),
    "level_id": ("ref.level_id", _set("unit", "level_id", str(uuid.uuid4()))),
    "building_ids": ("ref.building_ids", _building_ids),
    "unit_id": ("ref.unit_id", _set("anchor", "unit_id", str(uuid.uuid4()))),
    "anchor_id": ("ref.anchor_id", _set("fixture", "anchor_id", str(uuid.uuid4()))),
    "address_id": ("ref.address_id", _set("building", "address_id", str(uuid.uuid4()))),
    "winding": ("geom.valid", _reverse_unit_ring),
    "unit outside level": ("geom.unit_in_level", _move("unit", east_m=100.0)),
    "opening off the wall": ("geom.opening_boundary", _move("opening", north_m=1.0)),
    "fixture outside": ("geom.fixture_in_unit", _move("fixture", east_m=10.0)),
    "anchor outside": ("geom.anchor_in_unit", _move("anchor", north_m=50.0)),
    "display point outside": ("geom.display_point", _set("unit", "display_point", {"type": "Point", "coordinates": [0.0, 0.0]})),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BREAKS))
def test_each_broken_rule_is_caught(archive_files: dict[str, Any], case: str) -> None:
    rule, mutate = BREAKS[case]
    assert rule not in {v.rule for v in _without_known_gap(check_files(archive_files))}
    files = copy.deepcopy(archive_files)
    mutate(files)
    assert rule in {v.rule for v in check_files(files)}, case


# ---------------------------------------------------------------- which building, where to
def test_an_unknown_or_ambiguous_building_names_what_exists() -> None:
    known = [
        BuildingInfo("campus", "HB", 3, 2),
        BuildingInfo("other", "HB", 1, 1),
        BuildingInfo("other", "X", 1, 0),
    ]
    assert resolve_building(known, "HB", "other").site == "other"
    assert resolve_building(known, "X").building == "X"
    with pytest.raises(
        BuildingNotFoundError, match=r"several sites \('campus', 'other'\); pick one with --site"
    ):
        resolve_building(known, "HB")
    with pytest.raises(
        BuildingNotFoundError, match=r"no building 'Y'; the buildings are: 'HB' \(site 'campus'\)"
    ):
        resolve_building(known, "Y")
    with pytest.raises(LookupError, match="no building 'X' in site 'campus'"):
        resolve_building(known, "X", "campus")
    with pytest.raises(InvalidInputError, match="none yet"):
        resolve_building([], "HB")


def test_a_building_without_georeferenced_plans_is_refused(repo: Repository) -> None:
    repo.ensure_room("plain", site="campus", building="Annex")
    repo.save_plan("plain", box_plan(), walk_ids=[ingest_walk(repo, "plain")], param_hash="p")
    with pytest.raises(NothingToExportError, match=r"'Annex'.*nothing to export.*plain: no georeference"):
        load_building(repo, "Annex")


def test_out_must_be_a_file_of_the_right_kind_and_not_the_database(tmp_path: Path) -> None:
    db = tmp_path / "w2m.zip"
    db.write_bytes(b"")
    with pytest.raises(InvalidInputError, match="is a folder"):
        check_out_path(tmp_path, ".zip")
    with pytest.raises(InvalidInputError, match=r"must end in \.zip"):
        check_out_path(tmp_path / "x.geojson", ".zip")
    with pytest.raises(InvalidInputError, match="the plan database itself"):
        check_out_path(tmp_path / "." / "w2m.zip", ".zip", [db])
    assert check_out_path(tmp_path / "new" / "x.ZIP", ".zip", [db, None]) == tmp_path / "new" / "x.ZIP"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "x.zip"
    out.write_bytes(b"old")

    def broken(tmp: Path) -> None:
        tmp.write_bytes(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(out, broken)
    assert out.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["x.zip"]


def test_with_the_venue_address_the_archive_breaks_no_rule(building: Repository, tmp_path: Path) -> None:
    from storage.imdf_address import VenueAddress

    path = tmp_path / "HB.imdf.zip"
    address = VenueAddress("Rämistrasse 101", "Zürich", "CH", province="CH-ZH", postal_code="8092")
    write_imdf(load_building(building, "HB"), path, address=address)
    assert check_archive(path) == []
    files = read_archive(path)
    ((feature,),) = [files["address.geojson"]["features"]]
    (venue,) = files["venue.geojson"]["features"]
    assert venue["properties"]["address_id"] == feature["id"] and feature["geometry"] is None
    assert feature["properties"]["locality"] == "Zürich" and feature["properties"]["country"] == "CH"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"country": "Switzerland"}, "ISO 3166-1"),
        ({"province": "ZH"}, "ISO 3166-2"),
        ({"province": "US-NY"}, "ISO 3166-2 code of CH"),
        ({"locality": " "}, "locality is empty"),
    ],
)
def test_a_malformed_venue_address_is_refused(kwargs: dict[str, str], message: str) -> None:
    from storage.imdf_address import VenueAddress

    given = {"address": "Rämistrasse 101", "locality": "Zürich", "country": "CH", **kwargs}
    with pytest.raises(InvalidInputError, match=message):
        VenueAddress(**given)
