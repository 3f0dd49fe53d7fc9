import numpy as np
import pytest
import shapely
from scipy import ndimage

from tests.common import furnished_room, l_room, rect_cells, u_room
from w2m_core.errors import EmptyGeometryError
from w2m_core.grid import (
    HORIZONTAL,
    VERTICAL,
    BoundaryLoop,
    extract_boundary_loop,
    footprint_polygon,
    wall_masks,
)


def _loop_is_closed_and_clockwise(room_interior: np.ndarray) -> None:
    loop = extract_boundary_loop(room_interior)
    assert np.allclose(loop.end_m, np.roll(loop.start_m, -1, axis=0))
    ring = shapely.LinearRing(np.vstack([loop.start_m, loop.start_m[:1]]))
    assert not ring.is_ccw


@pytest.mark.parametrize("room", [l_room, u_room, furnished_room], ids=["L", "U", "furnished"])
def test_loop_is_closed_clockwise_and_covers_every_wall(room: object) -> None:
    g = room()  # type: ignore[operator]
    _loop_is_closed_and_clockwise(g.interior)
    loop = extract_boundary_loop(g.interior)
    wall_h, wall_v = wall_masks(g.interior)
    assert len(loop) == int(wall_h.sum() + wall_v.sum())
    got_h = {tuple(ix) for o, ix in zip(loop.orientation, loop.index, strict=True) if o == HORIZONTAL}
    assert got_h == {tuple(ix) for ix in np.argwhere(wall_h)}


def test_interior_is_on_the_right() -> None:
    g = l_room()
    loop = extract_boundary_loop(g.interior)
    mid = (loop.start_m + loop.end_m) / 2
    d = loop.direction
    right = mid + 0.1 * np.c_[d[:, 1], -d[:, 0]]
    left = mid - 0.1 * np.c_[d[:, 1], -d[:, 0]]
    poly = footprint_polygon(g)
    assert shapely.contains_xy(poly, right[:, 0], right[:, 1]).all()
    assert not shapely.contains_xy(poly, left[:, 0], left[:, 1]).any()
    ci = loop.inside_cell
    assert g.interior[ci[:, 0], ci[:, 1]].all()


def test_l_room_has_six_corners_and_known_perimeter() -> None:
    loop = extract_boundary_loop(l_room().interior)
    assert int(loop.is_corner_after.sum()) == 6
    assert len(loop) * 0.25 == pytest.approx(footprint_polygon(l_room()).length)


def test_u_room_has_eight_corners() -> None:
    assert int(extract_boundary_loop(u_room().interior).is_corner_after.sum()) == 8


def test_loop_starts_at_lowest_leftmost_horizontal_segment() -> None:
    loop = extract_boundary_loop(rect_cells(2, 4, 3, 6, 8) > 0)
    assert loop.orientation[0] == HORIZONTAL
    assert tuple(loop.index[0]) == (2, 3)
    assert tuple(loop.start_m[0]) == (1.0, 0.5) and tuple(loop.end_m[0]) == (0.75, 0.5)
    assert loop.orientation[1] == VERTICAL


def test_opposite_segments_of_a_rectangle_face_each_other() -> None:
    interior = rect_cells(2, 6, 2, 10, 12) > 0  # 8 wide, 4 high
    loop = extract_boundary_loop(interior)
    opp = loop.opposite()
    mid = (loop.start_m + loop.end_m) / 2
    for k in range(len(loop)):
        o = opp[k]
        assert loop.orientation[o] == loop.orientation[k]
        assert np.dot(loop.direction[k], loop.direction[o]) == pytest.approx(-1.0)
        axis = 0 if loop.orientation[k] == HORIZONTAL else 1
        assert mid[k, axis] == pytest.approx(mid[o, axis])


def test_opposite_in_l_room_crosses_only_interior() -> None:
    g = l_room()
    loop = extract_boundary_loop(g.interior)
    opp = loop.opposite()
    mid = (loop.start_m + loop.end_m) / 2
    poly = footprint_polygon(g)
    for k in range(len(loop)):
        line = shapely.LineString([mid[k], mid[opp[k]]])
        assert poly.buffer(1e-9).contains(line)


def test_distance_to_corner() -> None:
    loop = extract_boundary_loop(rect_cells(2, 6, 2, 10, 12) > 0)
    d = loop.distance_to_corner_m()
    assert d.min() == pytest.approx(0.125)
    assert d.max() == pytest.approx(3.5 * 0.25)  # middle of a long side of 8 segments


def test_holes_are_filled_and_only_largest_component_kept() -> None:
    m = rect_cells(2, 8, 2, 8, 12) > 0
    m[4:6, 4:6] = False
    m[10, 10] = True
    loop = extract_boundary_loop(m)
    assert len(loop) == 24


def test_empty_interior_raises() -> None:
    with pytest.raises(EmptyGeometryError):
        extract_boundary_loop(np.zeros((4, 4), bool))


def _opposite_one_ray_at_a_time(loop: BoundaryLoop) -> np.ndarray:
    """The opposite segments by walking each segment's ray alone, cell by cell (the definition)."""
    segments = {
        (int(o), int(i), int(j)): k
        for k, (o, (i, j)) in enumerate(zip(loop.orientation, loop.index, strict=True))
    }
    out = np.arange(len(loop))
    for k in range(len(loop)):
        dx, dy = loop.direction[k]
        step_x, step_y = round(dy), round(-dx)  # the right-hand normal: into the room
        ci, cj = (int(v) for v in loop.inside_cell[k])
        for _ in range(400):
            if loop.orientation[k] == HORIZONTAL:
                key = (HORIZONTAL, ci + 1, cj) if step_y > 0 else (HORIZONTAL, ci, cj)
            else:
                key = (VERTICAL, ci, cj + 1) if step_x > 0 else (VERTICAL, ci, cj)
            if key in segments:
                out[k] = segments[key]
                break
            ci, cj = ci + step_y, cj + step_x
    return out


@pytest.mark.parametrize("seed", range(6))
def test_opposite_of_ragged_rooms_matches_the_ray_walked_alone(seed: int) -> None:
    rng = np.random.default_rng(seed)
    mask = ndimage.binary_opening(rng.random((64, 64)) < 0.62)
    loop = extract_boundary_loop(mask)
    assert len(loop) > 50  # a ragged loop, not a box
    np.testing.assert_array_equal(loop.opposite(), _opposite_one_ray_at_a_time(loop))
