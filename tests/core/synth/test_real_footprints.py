"""Real footprints from the ILC sample maps: projection, axes, rectilinearity, loading."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyproj
import pytest
from shapely import affinity
from shapely.geometry import Polygon, box

from w2m_core.errors import InvalidInputError
from w2m_core.params import GridParams
from w2m_core.synth.real_footprints import (
    DEFAULT_ILC_ROOT,
    is_rectilinear,
    load_ilc_footprints,
    lonlat_polygon_to_local_m,
    rotate_to_own_axes,
    snap_footprint_to_cells,
)
from w2m_core.synth.rooms import room_mask_is_valid

GEOD = pyproj.Geod(ellps="WGS84")


def lonlat_rectangle(
    lon0: float, lat0: float, east_m: float, north_m: float, azimuth_deg: float = 90.0
) -> Polygon:
    """A rectangle with sides east_m (along azimuth) and north_m (90 degrees left of it), geodesically exact."""
    lon1, lat1, _ = GEOD.fwd(lon0, lat0, azimuth_deg, east_m)
    lon2, lat2, _ = GEOD.fwd(lon1, lat1, azimuth_deg - 90.0, north_m)
    lon3, lat3, _ = GEOD.fwd(lon0, lat0, azimuth_deg - 90.0, north_m)
    return Polygon([(lon0, lat0), (lon1, lat1), (lon2, lat2), (lon3, lat3)])


def side_lengths(poly: Polygon) -> np.ndarray:
    xy = np.asarray(poly.exterior.coords)
    return np.asarray(np.hypot(*np.diff(xy, axis=0).T))


def axis_aligned(poly: Polygon, tol_m: float = 1e-6) -> bool:
    d = np.diff(np.asarray(poly.exterior.coords), axis=0)
    return bool(np.all((np.abs(d[:, 0]) < tol_m) | (np.abs(d[:, 1]) < tol_m)))


@pytest.mark.parametrize(("lon0", "lat0"), [(120.0755, 30.2931), (8.54, 47.37), (-70.6, -33.4)])
def test_lonlat_rectangle_projects_to_its_size(lon0: float, lat0: float) -> None:
    poly_m = lonlat_polygon_to_local_m(lonlat_rectangle(lon0, lat0, 12.0, 5.0))
    sides = side_lengths(poly_m)
    np.testing.assert_allclose(sides, [12.0, 5.0, 12.0, 5.0], rtol=0.01)
    assert poly_m.area == pytest.approx(60.0, rel=0.01)
    c = poly_m.centroid
    assert abs(c.x) < 0.5 and abs(c.y) < 0.5  # centred on the polygon
    # East is +x, north is +y: the first side runs east.
    xy = np.asarray(poly_m.exterior.coords)
    assert xy[1, 0] - xy[0, 0] == pytest.approx(12.0, rel=0.01)


def test_lonlat_rejects_metres() -> None:
    with pytest.raises(InvalidInputError, match="lon/lat"):
        lonlat_polygon_to_local_m(box(1000.0, 2000.0, 1010.0, 2005.0))
    with pytest.raises(InvalidInputError):
        lonlat_polygon_to_local_m(Polygon())


@pytest.mark.parametrize("angle_deg", [0.0, 17.0, 30.0, -40.0, 44.0, 60.0, 135.0])
def test_rotate_to_own_axes_on_rotated_rectangle(angle_deg: float) -> None:
    rect = affinity.rotate(box(0, 0, 6, 2.5), angle_deg, origin=(1.0, 2.0))
    assert angle_deg % 90 == 0 or not is_rectilinear(rect, 3.0)
    out, rot = rotate_to_own_axes(rect)
    assert axis_aligned(out)
    assert is_rectilinear(out, 0.01)
    assert sorted(np.round(side_lengths(out), 6)) == [2.5, 2.5, 6.0, 6.0]
    # The rotation undoes the angle modulo 90 degrees and stays within a quarter turn.
    assert abs(rot) <= math.pi / 4 + 1e-12
    residual_deg = (math.degrees(rot) + angle_deg) % 90.0
    assert min(residual_deg, 90.0 - residual_deg) < 1e-6
    assert out.centroid.distance(rect.centroid) < 1e-9


def test_rotate_l_shape_dominated_by_long_edges() -> None:
    l_shape = Polygon([(0, 0), (8, 0), (8, 2), (2, 2), (2, 6), (0, 6)])
    out, rot = rotate_to_own_axes(affinity.rotate(l_shape, 25.0, origin="centroid"))
    assert rot == pytest.approx(math.radians(-25.0))
    assert axis_aligned(out, 1e-6)


def test_is_rectilinear_cases() -> None:
    assert is_rectilinear(box(0, 0, 4, 3), 3.0)
    assert not is_rectilinear(Polygon([(0, 0), (4, 0), (0, 3)]), 3.0)
    assert is_rectilinear(affinity.rotate(box(0, 0, 4, 3), 2.0), 3.0)
    assert not is_rectilinear(affinity.rotate(box(0, 0, 4, 3), 5.0), 3.0)
    chamfered = Polygon([(0, 0), (4, 0), (4, 2.9), (3.9, 3.0), (0, 3)])  # a 0.14 m chamfer
    assert is_rectilinear(chamfered, 3.0)
    assert not is_rectilinear(chamfered, 3.0, tiny_edge_m=0.1)
    with pytest.raises(InvalidInputError):
        is_rectilinear(box(0, 0, 1, 1), 50.0)


def test_snap_footprint_to_cells() -> None:
    m = snap_footprint_to_cells(box(10.02, 3.0, 13.1, 5.4), 0.25)  # 3.08 m x 2.4 m
    assert m.shape == (10, 12) and m.all()
    l_shape = Polygon([(0, 0), (3, 0), (3, 1.1), (1.0, 1.1), (1.0, 2.5), (0, 2.5)])
    m = snap_footprint_to_cells(l_shape, 0.25)
    assert m.shape == (10, 12)
    assert m.sum() == 12 * 4 + 4 * 6  # the 1.1 m edge snaps to 1.0 m


def write_floor(root: Path, floor: str, polys_lonlat: list[Polygon]) -> None:
    outline = {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]},
    }
    feats = [outline] + [
        {
            "type": "Feature",
            "geometry": {"type": "Polygon", "coordinates": [list(map(list, p.exterior.coords))]},
        }
        for p in polys_lonlat
    ]
    (root / floor).mkdir(parents=True)
    (root / floor / "geojson_map.json").write_text(
        json.dumps({"type": "FeatureCollection", "features": feats})
    )


def test_loader_on_a_tiny_hand_made_map(tmp_path: Path) -> None:
    lon0, lat0 = 120.0755, 30.2931
    keep = lonlat_rectangle(lon0, lat0, 4.0, 3.0, azimuth_deg=90.0 + 33.0)  # rotated: still kept
    dup = lonlat_rectangle(lon0 + 0.001, lat0, 3.0, 4.0)  # the same 3 m x 4 m room again
    huge = lonlat_rectangle(lon0, lat0 + 0.001, 40.0, 20.0)  # does not fit a 16 m grid
    thin = lonlat_rectangle(lon0, lat0 + 0.002, 5.0, 0.6)  # a side below 1 m
    tri = Polygon([(lon0, lat0), (lon0 + 1e-4, lat0), (lon0, lat0 + 1e-4)])  # not rectilinear
    write_floor(tmp_path, "F1", [keep, huge, thin])
    write_floor(tmp_path, "F2", [dup, tri])
    fps = load_ilc_footprints(tmp_path)
    assert len(fps) == 1
    assert fps[0].area == pytest.approx(12.0)
    assert fps[0].bounds == pytest.approx((0.0, 0.0, 4.0, 3.0))
    assert len(load_ilc_footprints(tmp_path, deduplicate=False)) == 2
    with pytest.raises(InvalidInputError, match=r"geojson_map\.json"):
        load_ilc_footprints(tmp_path / "nowhere")


@pytest.fixture(scope="module")
def ilc_footprints() -> list[Polygon]:
    if not DEFAULT_ILC_ROOT.is_dir():
        pytest.skip(f"ILC sample data not found at {DEFAULT_ILC_ROOT}; real-footprint regression skipped")
    return load_ilc_footprints()


def test_ilc_footprints_load(ilc_footprints: list[Polygon]) -> None:
    grid = GridParams()
    assert len(ilc_footprints) > 50
    for p in ilc_footprints:
        assert isinstance(p, Polygon) and p.is_valid and not p.interiors
        assert axis_aligned(p)
        assert is_rectilinear(p, 0.01)
        xy = np.asarray(p.exterior.coords)
        np.testing.assert_allclose(xy / 0.25, np.round(xy / 0.25), atol=1e-9)
        minx, miny, maxx, maxy = p.bounds
        assert (minx, miny) == (0.0, 0.0)
        assert max(maxx, maxy) <= (grid.n_cells - 2 * grid.margin_cells) * grid.cell_size_m
        assert side_lengths(p).min() >= 1.0 - 1e-9
        assert room_mask_is_valid(snap_footprint_to_cells(p, 0.25), 4)
    assert any(len(p.exterior.coords) > 5 for p in ilc_footprints)  # some are not rectangles
