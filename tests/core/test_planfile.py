"""Plan GeoJSON: writing a hand-built Plan, reading it back, and rejecting contract breaches."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from w2m_core.errors import InvalidInputError
from w2m_core.grid import make_grid
from w2m_core.planfile import (
    PlanFeatures,
    PlanNotFoundError,
    footprint_walls,
    geojson_geometry,
    local_crs_wkt,
    plan_features_from_geojson,
    plan_to_geojson,
    read_plan_geojson,
    write_plan_geojson,
)
from w2m_core.types import Plan, RigidTransform


def _plan(**overrides: Any) -> Plan:
    """A 4 m x 3 m room at (10, 20) in its walk frame, a door in the bottom wall, two furniture pieces."""
    cells = np.zeros((8, 8), np.uint8)
    cells[1:7, 1:7] = 1
    kw: dict[str, Any] = {
        "footprint": box(10.0, 20.0, 14.0, 23.0),
        "doors": (LineString([(11.0, 20.0), (11.9, 20.0)]),),
        "furniture": MultiPolygon([box(10.0, 22.0, 11.0, 23.0), box(13.2, 20.0, 14.0, 20.6)]),
        "footprint_confidence": 0.97,
        "door_confidences": (0.8,),
        "furniture_confidences": (0.6, 0.55),
        "grid": make_grid(cells, cell_size_m=0.5),
        "transform": RigidTransform(0.1, (10.0, 20.0), (2.0, 2.0)),
        "model_version": "test-0.1",
        "n_walks": 2,
        "extra": {"note": "hand-built", "scores": np.array([0.5, 0.25]), "n": np.int64(3), "bad": object()},
    }
    kw.update(overrides)
    return Plan(**kw)


def _kinds(obj: dict[str, Any]) -> list[str]:
    return [f["properties"]["kind"] for f in obj["features"]]


# ---------------------------------------------------------------------------------------------- writing


def test_collection_layout_and_properties() -> None:
    obj = plan_to_geojson(_plan())
    assert obj["type"] == "FeatureCollection"
    assert _kinds(obj) == ["footprint", "door", "furniture", "furniture"] + ["wall"] * 5
    types = [f["geometry"]["type"] for f in obj["features"]]
    assert types == ["Polygon", "LineString", "Polygon", "Polygon"] + ["LineString"] * 5
    assert [f["properties"]["confidence"] for f in obj["features"]] == [0.97, 0.8, 0.6, 0.55] + [0.97] * 5
    props = obj["properties"]
    assert props["model_version"] == "test-0.1"
    assert props["cell_size_m"] == 0.5
    assert props["n_walks"] == 2
    assert props["note"] == "hand-built"
    assert props["scores"] == [0.5, 0.25]
    assert props["n"] == 3
    assert "bad" not in props
    assert props["grid_transform"] == {
        "rotation_rad": 0.1,
        "pivot_walk_m": [10.0, 20.0],
        "pivot_grid_m": [2.0, 2.0],
    }
    assert "crs" not in props  # a local frame: no named CRS
    assert obj["crs"] == {"type": "name", "properties": {"name": local_crs_wkt("walk")}}
    json.dumps(obj, allow_nan=False)


def test_coordinates_are_written_as_they_are_rounded_to_a_millimetre() -> None:
    fp = Polygon([(0.00049, 0.0), (3.14159265, 0.0), (3.14159265, 2.71828), (0.0, 2.71828)])
    obj = plan_to_geojson(_plan(footprint=fp, doors=(), door_confidences=()))
    ring = obj["features"][0]["geometry"]["coordinates"][0]
    assert ring[0] == [0.0, 0.0]
    assert [3.142, 2.718] in ring
    assert all(round(c, 3) == c for xy in ring for c in xy)
    door = plan_to_geojson(_plan())["features"][1]["geometry"]["coordinates"]
    assert door == [[11.0, 20.0], [11.9, 20.0]]


def test_polygons_follow_rfc7946_winding() -> None:
    clockwise = Polygon([(0, 0), (0, 3), (4, 3), (4, 0)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    obj = plan_to_geojson(_plan(footprint=clockwise, doors=(), door_confidences=()))
    ext, hole = (np.asarray(r) for r in obj["features"][0]["geometry"]["coordinates"])

    def signed_area(r: np.ndarray) -> float:
        return float(np.sum(r[:-1, 0] * r[1:, 1] - r[1:, 0] * r[:-1, 1]) / 2)

    assert signed_area(ext) > 0 > signed_area(hole)


def test_collinear_door_is_reduced_to_its_endpoints_and_a_bent_one_refused() -> None:
    ok = _plan(doors=(LineString([(11, 20), (11.5, 20), (12, 20)]),))
    assert plan_to_geojson(ok)["features"][1]["geometry"]["coordinates"] == [[11.0, 20.0], [12.0, 20.0]]
    bent = _plan(doors=(LineString([(11, 20), (11.5, 20.2), (12, 20)]),))
    with pytest.raises(InvalidInputError, match="door 0 is not straight"):
        plan_to_geojson(bent)


def test_empty_footprint_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="empty"):
        plan_to_geojson(_plan(footprint=Polygon()))


def test_no_doors_no_furniture() -> None:
    obj = plan_to_geojson(
        _plan(doors=(), door_confidences=(), furniture=MultiPolygon(), furniture_confidences=())
    )
    assert _kinds(obj) == ["footprint"] + ["wall"] * 4
    features = plan_features_from_geojson(obj)
    assert features.doors == ()
    assert features.furniture.is_empty


def test_crs_is_recorded_not_applied() -> None:
    obj = plan_to_geojson(_plan(), crs="epsg:32632")
    assert obj["crs"] == {"type": "name", "properties": {"name": "EPSG:32632"}}
    assert obj["properties"]["crs"] == "EPSG:32632"
    assert obj["features"][1]["geometry"]["coordinates"] == [[11.0, 20.0], [11.9, 20.0]]


@pytest.mark.parametrize("crs", ["EPSG:4326", "not a crs"])
def test_crs_must_be_projected_metres(crs: str) -> None:
    with pytest.raises(InvalidInputError, match="crs="):
        plan_to_geojson(_plan(), crs=crs)


# ---------------------------------------------------------------------------------------------- round trip


def test_write_read_round_trip(tmp_path: Path) -> None:
    plan = _plan()
    p = write_plan_geojson(plan, tmp_path / "room.geojson")
    got = read_plan_geojson(p, strict=True)
    assert isinstance(got, PlanFeatures)
    assert got.footprint.equals(plan.footprint)
    assert len(got.doors) == 1
    assert got.doors[0].equals(plan.doors[0])
    assert len(got.furniture.geoms) == 2
    assert all(a.equals(b) for a, b in zip(got.furniture.geoms, plan.furniture.geoms, strict=True))
    assert got.footprint_confidence == 0.97
    assert got.door_confidences == (0.8,)
    assert got.furniture_confidences == (0.6, 0.55)
    assert (got.model_version, got.cell_size_m, got.n_walks) == ("test-0.1", 0.5, 2)
    assert not list(tmp_path.glob(".*tmp*"))


# ---------------------------------------------------------------------------------------------- reading


def _valid() -> dict[str, Any]:
    return plan_to_geojson(_plan())


def _set(obj: dict[str, Any], k: int, **geometry_or_props: Any) -> dict[str, Any]:
    out = copy.deepcopy(obj)
    for key, value in geometry_or_props.items():
        if key in ("type", "coordinates"):
            out["features"][k]["geometry"][key] = value
        else:
            out["features"][k]["properties"][key] = value
    return out


def _drop(obj: dict[str, Any], k: int) -> dict[str, Any]:
    out = copy.deepcopy(obj)
    del out["features"][k]
    return out


def _append(obj: dict[str, Any], feature: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(obj)
    out["features"].append(feature)
    return out


SQUARE = [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]
BOWTIE = [[[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]]


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (lambda v: {"type": "Feature"}, "expected a GeoJSON FeatureCollection"),
        (lambda v: {**v, "features": {}}, "'features' must be a list"),
        (lambda v: _drop(v, 0), "exactly one footprint feature, found 0"),
        (lambda v: _append(v, copy.deepcopy(v["features"][0])), "found 2 (features 0, 9)"),
        (
            lambda v: _set(v, 1, coordinates=[[11, 20], [11.5, 20], [12, 20]]),
            "feature 1 (kind 'door'): a door must be a 2-point",
        ),
        (
            lambda v: _set(v, 1, coordinates=[[11, 20], [11, 20]]),
            "feature 1 (kind 'door'): the door has zero length",
        ),
        (
            lambda v: _set(v, 1, type="Polygon", coordinates=SQUARE),
            "feature 1 (kind 'door'): a door must be a LineString",
        ),
        (
            lambda v: _set(v, 2, type="LineString", coordinates=[[0, 0], [1, 1]]),
            "feature 2 (kind 'furniture'): furniture must be",
        ),
        (lambda v: _set(v, 2, coordinates=BOWTIE), "feature 2 (kind 'furniture'): the polygon is invalid"),
        (
            lambda v: _set(v, 0, type="MultiPolygon", coordinates=[SQUARE]),
            "feature 0 (kind 'footprint'): a footprint must be a Polygon",
        ),
        (lambda v: _set(v, 3, confidence=1.5), "feature 3 (kind 'furniture'): properties.confidence must be"),
        (lambda v: _set(v, 1, confidence=True), "feature 1 (kind 'door'): properties.confidence"),
        (lambda v: _set(v, 1, confidence=float("nan")), "feature 1 (kind 'door'): properties.confidence"),
        (lambda v: _set(v, 0, confidence=None), "feature 0 (kind 'footprint'): properties.confidence"),
        (
            lambda v: _set(v, 1, coordinates=[[11, 20], [float("inf"), 20]]),
            "feature 1 (kind 'door'): [inf, 20]",
        ),
        (lambda v: _set(v, 1, coordinates=[[11, 20], ["a", 20]]), "feature 1 (kind 'door')"),
        (lambda v: _set(v, 2, coordinates=[[[0, 0], [1, 0], [0, 0]]]), "ring needs at least 4 positions"),
        (lambda v: _set(v, 2, kind=None), "feature 2: properties.kind"),
        (
            lambda v: _append(v, {"type": "Feature", "properties": {"confidence": 1}, "geometry": None}),
            "feature 9: properties.kind is missing",
        ),
        (
            lambda v: _append(v, {"type": "Feature", "properties": {"kind": "door", "confidence": 1}}),
            "feature 9 (kind 'door'): the geometry is missing",
        ),
    ],
)
def test_reader_rejects_with_source_and_feature_index(make: Any, expected: str) -> None:
    with pytest.raises(InvalidInputError) as info:
        plan_features_from_geojson(make(_valid()), source="room.geojson")
    msg = str(info.value)
    assert msg.startswith("room.geojson"), msg
    assert expected in msg, msg


def test_unknown_kind_is_kept_aside() -> None:
    # A kind this reader does not know (here: a window from a newer writer) is kept, not rejected.
    window = {"type": "Feature", "properties": {"kind": "window"}, "geometry": None}
    got = plan_features_from_geojson(_append(_valid(), window))
    assert got.extra_features == (window,)


def test_multipolygon_furniture_is_split_into_polygons() -> None:
    mp = {"type": "MultiPolygon", "coordinates": [SQUARE, [[[2, 2], [3, 2], [3, 3], [2, 2]]]]}
    obj = _valid()
    obj["features"][2]["geometry"] = mp
    got = plan_features_from_geojson(obj)
    assert len(got.furniture.geoms) == 3
    assert got.furniture_confidences == (0.6, 0.6, 0.55)


def test_strict_checks_doors_on_boundary_and_furniture_inside() -> None:
    off = _set(_valid(), 1, coordinates=[[11, 21], [12, 21]])
    plan_features_from_geojson(off)  # lenient by default
    with pytest.raises(InvalidInputError, match=r"feature 1 .*not on the footprint boundary"):
        plan_features_from_geojson(off, strict=True)
    out = _set(_valid(), 3, coordinates=[[[13, 19], [14, 19], [14, 20], [13, 20], [13, 19]]])
    with pytest.raises(InvalidInputError, match=r"feature 3 .*not inside the footprint"):
        plan_features_from_geojson(out, strict=True)


def test_missing_file_and_bad_json(tmp_path: Path) -> None:
    with pytest.raises(PlanNotFoundError) as info:
        read_plan_geojson(tmp_path / "none.geojson")
    assert isinstance(info.value, FileNotFoundError)
    p = tmp_path / "bad.geojson"
    p.write_text('{"type": "FeatureCollection",\n "features": [}')
    with pytest.raises(InvalidInputError, match=r"bad\.geojson line 2 column"):
        read_plan_geojson(p)
    q = tmp_path / "bad2.geojson"
    q.write_text(json.dumps(_drop(_valid(), 0)))
    with pytest.raises(InvalidInputError, match=r"bad2\.geojson: expected exactly one footprint"):
        read_plan_geojson(q)


# ---------------------------------------------------------------------------------------------- walls, ids, CRS


def test_walls_are_the_footprint_boundary_less_its_doors() -> None:
    plan = _plan()
    walls = footprint_walls(plan.footprint, plan.doors)
    assert [len(w.coords) for w in walls] == [2] * 5
    assert sorted(round(w.length, 6) for w in walls) == [1.0, 2.1, 3.0, 3.0, 4.0]
    edge = plan.footprint.boundary
    assert all(edge.buffer(1e-9).covers(w) for w in walls)
    assert all(w.intersection(plan.doors[0]).length == 0 for w in walls)
    assert sum(w.length for w in walls) + plan.doors[0].length == pytest.approx(edge.length)
    obj = plan_to_geojson(plan)
    written = [f for f in obj["features"] if f["properties"]["kind"] == "wall"]
    assert [f["geometry"]["coordinates"] for f in written] == [[list(xy) for xy in w.coords] for w in walls]
    assert [f["properties"]["length_m"] for f in written] == [round(w.length, 4) for w in walls]


def test_walls_follow_the_winding_and_include_holes() -> None:
    clockwise = Polygon([(0, 0), (0, 3), (4, 3), (4, 0)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    walls = footprint_walls(clockwise)
    assert len(walls) == 8
    ext = np.array([w.coords[0] for w in walls[:4]] + [walls[0].coords[0]])
    hole = np.array([w.coords[0] for w in walls[4:]] + [walls[4].coords[0]])
    assert Polygon(ext).exterior.is_ccw and not Polygon(hole).exterior.is_ccw
    # a door along a whole edge leaves no wall there; a door off the boundary cuts nothing
    assert len(footprint_walls(box(0, 0, 4, 3), [LineString([(0, 0), (4, 0)])])) == 3
    assert len(footprint_walls(box(0, 0, 4, 3), [LineString([(1, 1), (2, 1)])])) == 4


def test_feature_ids_are_stable_and_unique() -> None:
    a, b = plan_to_geojson(_plan(), id_prefix="r1/v2/"), plan_to_geojson(_plan(), id_prefix="r1/v2/")
    ids = [f["id"] for f in a["features"]]
    assert ids == [f["id"] for f in b["features"]] and len(set(ids)) == len(ids)
    assert ids[:4] == ["r1/v2/footprint-0", "r1/v2/door-0", "r1/v2/furniture-0", "r1/v2/furniture-1"]
    assert ids[4:] == [f"r1/v2/wall-{k}" for k in range(5)]
    assert plan_to_geojson(_plan())["features"][0]["id"] == "footprint-0"


def test_geojson_geometry_rounds_and_winds_every_polygon() -> None:
    cw = Polygon([(0, 0), (0, 1.23456789), (1, 1)])
    multi = MultiPolygon(
        [cw, Polygon([(5, 5), (5, 6), (6, 6), (6, 5)], [[(5.2, 5.2), (5.8, 5.2), (5.5, 5.8)]])]
    )
    g = geojson_geometry(multi, digits=7)
    assert g["type"] == "MultiPolygon"
    for poly in g["coordinates"]:
        assert Polygon(poly[0]).exterior.is_ccw
        assert all(not Polygon(r).exterior.is_ccw for r in poly[1:])
    assert [0.0, 1.2345679] in g["coordinates"][0][0]
    line = geojson_geometry(LineString([(1.00049, 2), (3, 4)]))
    assert line == {"type": "LineString", "coordinates": [[1.0, 2.0], [3.0, 4.0]]}


def test_walls_read_back_and_are_checked_in_strict_mode() -> None:
    obj = _valid()
    got = plan_features_from_geojson(obj, strict=True)
    assert len(got.walls) == 5 and got.wall_confidences == (0.97,) * 5
    assert all(w.length > 0 for w in got.walls)
    off = _set(obj, 4, coordinates=[[11, 21], [12, 21]])
    plan_features_from_geojson(off)
    with pytest.raises(
        InvalidInputError, match=r"feature 4 \(kind 'wall'\): the wall is not on the footprint"
    ):
        plan_features_from_geojson(off, strict=True)
    with pytest.raises(InvalidInputError, match=r"feature 4 \(kind 'wall'\): a wall must be a LineString"):
        plan_features_from_geojson(_set(obj, 4, type="Polygon", coordinates=SQUARE))
    # a file of the first format (no walls, no ids, no crs member) still reads
    old = copy.deepcopy(obj)
    old["features"] = [f for f in old["features"] if f["properties"]["kind"] != "wall"]
    for f in old["features"]:
        del f["id"]
    del old["crs"]
    got = plan_features_from_geojson(old, strict=True)
    assert got.walls == () and len(got.doors) == 1


def test_gdal_reads_a_walk_frame_file_as_local_metres(tmp_path: Path) -> None:
    """An independent reader (GDAL through pyogrio) sees metres of a local engineering CRS."""
    pyogrio = pytest.importorskip("pyogrio", reason="pyogrio (GDAL) is the independent reader")
    import pyproj

    p = write_plan_geojson(_plan(), tmp_path / "plan.geojson")
    meta, _, wkb, fields = pyogrio.raw.read(p)
    crs = pyproj.CRS.from_user_input(meta["crs"])
    assert not crs.is_geographic and not crs.is_projected
    assert crs.type_name == "Engineering CRS" and crs.axis_info[0].unit_name == "metre"
    kinds = list(fields[list(meta["fields"]).index("kind")])
    assert {k: kinds.count(k) for k in set(kinds)} == {"footprint": 1, "door": 1, "furniture": 2, "wall": 5}
    geoms = shapely.from_wkb(wkb)
    fp = geoms[kinds.index("footprint")]
    assert fp.geom_type == "Polygon" and fp.exterior.is_ccw and fp.bounds == (10.0, 20.0, 14.0, 23.0)
    assert {g.geom_type for g, k in zip(geoms, kinds, strict=True) if k in ("door", "wall")} == {"LineString"}


def test_walls_and_doors_of_a_planned_room_tile_its_boundary() -> None:
    """On a plan of the pipeline, walls and doors cover the footprint's boundary once, no more."""
    from w2m_core.pipeline import plan_walks
    from w2m_core.testing import rectangle_loop

    plan = plan_walks([rectangle_loop(5.0, 3.0)])
    walls = footprint_walls(plan.footprint, plan.doors)
    edge = plan.footprint.boundary
    assert len(walls) >= 4 and plan.doors
    assert sum(w.length for w in walls) + sum(d.length for d in plan.doors) == pytest.approx(edge.length)
    covered = shapely.union_all([*walls, *plan.doors])
    assert covered.symmetric_difference(edge).length < 1e-6
    features = plan_features_from_geojson(plan_to_geojson(plan), strict=True)
    assert len(features.walls) == len(walls) and features.wall_confidences[0] == plan.footprint_confidence
