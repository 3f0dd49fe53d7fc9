import numpy as np
import pytest
from shapely.geometry import LineString, Polygon, box

from tests.common import furnished_room, l_room, u_room
from w2m_core.errors import EmptyGeometryError
from w2m_core.grid import (
    door_segments,
    empty_grid,
    footprint_polygon,
    lines_to_door_masks,
    mask_to_polygons,
    polygons_to_mask,
)


@pytest.mark.parametrize("room", [l_room, u_room, furnished_room], ids=["L", "U", "furnished"])
def test_grid_polygon_round_trip(room: object) -> None:
    g = room()  # type: ignore[operator]
    poly = footprint_polygon(g)
    assert isinstance(poly, Polygon) and poly.is_valid
    assert poly.area == pytest.approx(g.interior.sum() * 0.25**2)
    assert np.array_equal(polygons_to_mask(poly, g.n_cells, g.cell_size_m), g.interior)


def test_l_room_polygon_has_six_corners() -> None:
    poly = footprint_polygon(l_room())
    assert len(poly.exterior.coords) - 1 == 6


def test_u_room_polygon_has_eight_corners() -> None:
    assert len(footprint_polygon(u_room()).exterior.coords) - 1 == 8


def test_furniture_round_trip() -> None:
    g = furnished_room()
    furn = mask_to_polygons(g.furniture, g.cell_size_m)
    assert len(furn.geoms) == 1
    assert furn.geoms[0].equals(box(7.5, 7.0, 8.5, 8.0))
    assert np.array_equal(polygons_to_mask(furn, g.n_cells, g.cell_size_m), g.furniture)


def test_corner_touching_cells_are_separate_polygons() -> None:
    m = np.zeros((4, 4), bool)
    m[0, 0] = m[1, 1] = True
    assert len(mask_to_polygons(m).geoms) == 2


def test_door_lines_round_trip() -> None:
    g = furnished_room()
    door_h, door_v = lines_to_door_masks(door_segments(g), g.n_cells, g.cell_size_m)
    assert np.array_equal(door_h, g.door_h) and np.array_equal(door_v, g.door_v)


def test_vertical_door_line_to_mask() -> None:
    door_h, door_v = lines_to_door_masks([LineString([(2.0, 1.0), (2.0, 2.0)])], 16, 0.25)
    assert door_h.sum() == 0
    assert np.array_equal(np.argwhere(door_v), [[4, 8], [5, 8], [6, 8], [7, 8]])


def test_empty_grid_has_no_footprint() -> None:
    with pytest.raises(EmptyGeometryError, match="no interior"):
        footprint_polygon(empty_grid(8))
