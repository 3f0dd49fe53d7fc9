import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import box

from tests.common import furnished_room, l_room, rect_cells
from w2m_core.errors import InvalidInputError
from w2m_core.grid import (
    door_segments,
    footprint_polygon,
    make_grid,
    segments_from_cells,
    shift_grid,
    transform_grid,
    wall_masks,
)
from w2m_core.types import Cell, FloorPlanGrid, Seg


def test_single_cell_has_four_walls() -> None:
    c = np.zeros((3, 3), np.uint8)
    c[1, 1] = Cell.IN
    h, v = segments_from_cells(c)
    assert h.sum() == 2 and v.sum() == 2
    assert h[1, 1] == h[2, 1] == Seg.WALL
    assert v[1, 1] == v[1, 2] == Seg.WALL


def test_furniture_counts_as_interior_for_walls() -> None:
    c = rect_cells(1, 3, 1, 3, 4)
    c[1, 1] = Cell.FURN
    h, v = wall_masks(c != Cell.OUT)
    assert int(h.sum() + v.sum()) == 8  # perimeter of a 2 x 2 block


def test_interior_on_grid_border_gets_walls_on_the_border() -> None:
    h, v = wall_masks(np.ones((2, 2), bool))
    assert h[0].all() and h[2].all() and v[:, 0].all() and v[:, 2].all()
    assert not h[1].any() and not v[:, 1].any()


def test_door_off_wall_is_rejected() -> None:
    c = rect_cells(1, 3, 1, 3, 4)
    door_h = np.zeros((5, 4), bool)
    door_h[2, 1] = True  # between two interior cells
    with pytest.raises(InvalidInputError, match="not on a wall"):
        segments_from_cells(c, door_h=door_h)


def test_grid_rejects_bad_shapes() -> None:
    with pytest.raises(InvalidInputError, match="seg_h"):
        FloorPlanGrid(np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), np.zeros((4, 5), np.uint8))
    with pytest.raises(InvalidInputError, match="labels outside"):
        make_grid(np.full((4, 4), 7, np.uint8))


def test_grid_arrays_are_read_only() -> None:
    g = furnished_room()
    with pytest.raises(ValueError, match="read-only"):
        g.cells[0, 0] = 1


def test_maps_of_furnished_room() -> None:
    g = furnished_room()
    assert g.interior.sum() == 12 * 16
    assert g.furniture.sum() == 16
    assert g.free.sum() == 12 * 16 - 16
    assert g.door_h.sum() == 4 and g.door_v.sum() == 0


def test_door_segments_of_furnished_room() -> None:
    (door,) = door_segments(furnished_room())
    assert door.coords[:] == [(6.5, 6.0), (7.5, 6.0)]


@pytest.mark.parametrize("k", [0, 1, 2, 3])
@pytest.mark.parametrize("flip", [False, True])
def test_transform_grid_matches_rotating_the_polygon(k: int, flip: bool) -> None:
    g = l_room()
    t = transform_grid(g, k, flip)
    size = g.n_cells * g.cell_size_m
    expected = affinity.rotate(footprint_polygon(g), 90 * k, origin=(size / 2, size / 2))
    if flip:
        expected = affinity.scale(expected, -1, 1, origin=(size / 2, size / 2))
    assert footprint_polygon(t).symmetric_difference(expected).area < 1e-9
    # walls stay consistent with the cells
    h, v = segments_from_cells(t.cells)
    assert np.array_equal(h, t.seg_h) and np.array_equal(v, t.seg_v)


def test_transform_grid_carries_doors() -> None:
    g = furnished_room()
    size = g.n_cells * g.cell_size_m
    for k in range(4):
        t = transform_grid(g, k)
        (door,) = door_segments(t)
        expected = affinity.rotate(door_segments(g)[0], 90 * k, origin=(size / 2, size / 2))
        assert door.hausdorff_distance(expected) < 1e-9


def test_shift_grid_moves_by_whole_cells() -> None:
    g = furnished_room()
    s = shift_grid(g, 2, -3)
    assert footprint_polygon(s).equals(affinity.translate(footprint_polygon(g), -0.75, 0.5))
    with pytest.raises(InvalidInputError, match="out of the"):
        shift_grid(g, 40, 0)


def test_footprint_of_rectangle_is_the_box() -> None:
    g = make_grid(rect_cells(4, 16, 8, 24, 32))
    assert footprint_polygon(g).equals(box(2.0, 1.0, 6.0, 4.0))
