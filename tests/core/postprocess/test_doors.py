import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.grid import HORIZONTAL, VERTICAL, BoundaryLoop, extract_boundary_loop, make_grid
from w2m_core.postprocess import (
    clean_door_labels,
    door_masks_to_loop_labels,
    drop_isolated_doors,
    endpoint_door_labels,
    loop_labels_to_door_masks,
)
from w2m_core.types import Seg


def _room(n: int = 20, rows: tuple[int, int] = (1, 13), cols: tuple[int, int] = (1, 17)) -> np.ndarray:
    m = np.zeros((n, n), dtype=bool)
    m[rows[0] : rows[1], cols[0] : cols[1]] = True
    return m


def _k(loop: BoundaryLoop, o: int, i: int, j: int) -> int:
    """Loop position of segment (orientation, i, j)."""
    hit = np.nonzero((loop.orientation == o) & (loop.index[:, 0] == i) & (loop.index[:, 1] == j))[0]
    assert hit.size == 1
    return int(hit[0])


def _top(loop: BoundaryLoop, row: int, cols: range) -> list[int]:
    """Loop positions of the top-wall segments h[row, j] for j in cols."""
    return [_k(loop, HORIZONTAL, row, j) for j in cols]


def _labels(loop: BoundaryLoop, ks: list[int]) -> np.ndarray:
    d = np.zeros(len(loop), dtype=bool)
    d[ks] = True
    return d


def _door_set(d: np.ndarray) -> set[int]:
    return {int(k) for k in np.nonzero(d)[0]}


@pytest.fixture
def loop() -> BoundaryLoop:
    # Rows 1..12, columns 1..16: the top wall is h[13, 1..16], 16 segments between two corners.
    return extract_boundary_loop(_room())


def test_two_segment_door_grows_to_four_centred(loop: BoundaryLoop) -> None:
    out = clean_door_labels(_labels(loop, _top(loop, 13, range(8, 10))), loop)
    assert _door_set(out) == set(_top(loop, 13, range(7, 11)))


def test_six_segment_door_shrinks_to_four_centred(loop: BoundaryLoop) -> None:
    out = clean_door_labels(_labels(loop, _top(loop, 13, range(5, 11))), loop)
    assert _door_set(out) == set(_top(loop, 13, range(6, 10)))


def test_seven_segment_door_shrinks_to_four_half_a_segment_later(loop: BoundaryLoop) -> None:
    # Columns 5..11 (centre x = 8.5 cells); no 4-wide door is centred there, so it goes half a segment
    # later in loop order. The top wall runs west to east (clockwise), so "later" is east: 7..10.
    out = clean_door_labels(_labels(loop, _top(loop, 13, range(5, 12))), loop)
    assert _door_set(out) == set(_top(loop, 13, range(7, 11)))


def test_isolated_node_is_dropped(loop: BoundaryLoop) -> None:
    out = clean_door_labels(_labels(loop, _top(loop, 13, range(8, 9))), loop)
    assert not out.any()
    d = np.array([False, True, False, True, True, False], dtype=bool)
    assert drop_isolated_doors(d).tolist() == [False, False, False, True, True, False]
    # the loop is cyclic: the first node's previous node is the last one
    assert drop_isolated_doors(np.array([True, False, False, True], dtype=bool)).tolist() == [
        True,
        False,
        False,
        True,
    ]


def test_door_near_a_corner_is_shifted_onto_its_straight_wall(loop: BoundaryLoop) -> None:
    # Three nodes at the east end of the top wall and one round the corner on the east wall.
    ks = [*_top(loop, 13, range(14, 17)), _k(loop, VERTICAL, 12, 17)]
    out = clean_door_labels(_labels(loop, ks), loop)
    assert _door_set(out) == set(_top(loop, 13, range(13, 17)))


def test_door_wrapping_the_loop_start_is_handled(loop: BoundaryLoop) -> None:
    # The loop starts at the west end of the bottom wall (h[1, 1]); its predecessor is h[1, 2].
    assert _k(loop, HORIZONTAL, 1, 1) == 0
    ks = [_k(loop, HORIZONTAL, 1, j) for j in (1, 2)]
    assert sorted(ks) == [0, len(loop) - 1]
    out = clean_door_labels(_labels(loop, ks), loop)
    expected = {_k(loop, HORIZONTAL, 1, j) for j in range(1, 5)}  # slid east, off the corner
    assert _door_set(out) == expected
    # a run across the start and round the corner (three bottom nodes, one west) lands the same
    ks = [_k(loop, HORIZONTAL, 1, j) for j in (1, 2, 3)] + [_k(loop, VERTICAL, 1, 1)]
    assert _door_set(clean_door_labels(_labels(loop, ks), loop)) == expected


def test_overlapping_doors_are_merged(loop: BoundaryLoop) -> None:
    # Two 2-wide doors one segment apart grow into each other (columns 4..7 and 7..10): they merge into
    # one 4-wide door centred on the span 4..10 (centre x = 7.5, so half a segment later: 6..9).
    ks = _top(loop, 13, range(5, 7)) + _top(loop, 13, range(8, 10))
    out = clean_door_labels(_labels(loop, ks), loop)
    assert _door_set(out) == set(_top(loop, 13, range(6, 10)))
    # Far apart they stay two doors.
    ks = _top(loop, 13, range(2, 4)) + _top(loop, 13, range(12, 14))
    out = clean_door_labels(_labels(loop, ks), loop)
    assert _door_set(out) == set(_top(loop, 13, range(1, 5))) | set(_top(loop, 13, range(11, 15)))


def test_touching_doors_are_merged(loop: BoundaryLoop) -> None:
    # Two 4-wide doors side by side (no wall between them) become one 4-wide door.
    ks = _top(loop, 13, range(3, 11))
    out = clean_door_labels(_labels(loop, ks), loop)
    assert int(out.sum()) == 4


def test_short_straight_wall_takes_the_whole_wall() -> None:
    room = _room(12, (1, 7), (1, 9))
    room[7, 3:5] = True  # a 2-cell bump on the top wall: its top is a 2-segment straight run
    loop = extract_boundary_loop(room)
    ks = [_k(loop, HORIZONTAL, 8, j) for j in (3, 4)]
    out = clean_door_labels(_labels(loop, ks), loop)
    assert _door_set(out) == set(ks)


def test_door_on_one_segment_walls_only_is_dropped() -> None:
    # A staircase wall: every straight run is one segment long, so no door of 2+ segments fits.
    room = np.zeros((10, 10), dtype=bool)
    for i in range(1, 7):
        room[i, 1 : 8 - i] = True
    loop = extract_boundary_loop(room)
    c = loop.is_corner_after
    k = next(k for k in range(1, len(loop) - 1) if c[k - 1] and c[k] and c[k + 1])
    assert not clean_door_labels(_labels(loop, [k, k + 1]), loop).any()
    # with a door width of 1 the run is placed on one of the two one-segment walls
    assert int(clean_door_labels(_labels(loop, [k, k + 1]), loop, width_segments=1).sum()) == 1


def test_probabilities_are_thresholded(loop: BoundaryLoop) -> None:
    p = np.zeros(len(loop))
    p[_top(loop, 13, range(8, 10))] = [0.6, 0.9]
    p[_top(loop, 13, range(2, 4))] = [0.4, 0.45]
    out = clean_door_labels(p, loop)
    assert _door_set(out) == set(_top(loop, 13, range(7, 11)))


def test_all_wall_stays_all_wall(loop: BoundaryLoop) -> None:
    assert not clean_door_labels(np.zeros(len(loop), dtype=bool), loop).any()


def test_round_trip_grid_loop_labels_masks() -> None:
    interior = _room(12, (1, 7), (1, 9))
    n = interior.shape[0]
    door_h = np.zeros((n + 1, n), dtype=bool)
    door_v = np.zeros((n, n + 1), dtype=bool)
    door_h[7, 3:7] = True  # top wall
    door_v[2:6, 9] = True  # east wall
    door_h[1, 1:3] = True  # bottom wall, across the loop start
    grid = make_grid(interior.astype(np.uint8), door_h, door_v)
    loop = extract_boundary_loop(grid.interior)
    labels = door_masks_to_loop_labels(grid, loop)
    assert int(labels.sum()) == 10
    h, v = loop_labels_to_door_masks(labels, loop, n)
    np.testing.assert_array_equal(h, door_h)
    np.testing.assert_array_equal(v, door_v)
    again = make_grid(grid.cells, h, v)
    np.testing.assert_array_equal(again.seg_h, grid.seg_h)
    np.testing.assert_array_equal(again.seg_v, grid.seg_v)
    assert (grid.seg_h == Seg.DOOR).sum() + (grid.seg_v == Seg.DOOR).sum() == 10


def test_cleaned_doors_map_onto_walls(loop: BoundaryLoop) -> None:
    ks = [*_top(loop, 13, range(14, 17)), _k(loop, VERTICAL, 12, 17)]
    h, v = loop_labels_to_door_masks(clean_door_labels(_labels(loop, ks), loop), loop, 20)
    grid = make_grid(_room().astype(np.uint8), h, v)  # raises if a door is off the walls
    assert (grid.seg_h == Seg.DOOR).sum() == 4
    assert (grid.seg_v == Seg.DOOR).sum() == 0


def test_bad_input_raises(loop: BoundaryLoop) -> None:
    with pytest.raises(InvalidInputError, match="one label per loop segment"):
        clean_door_labels(np.zeros(3, dtype=bool), loop)
    with pytest.raises(InvalidInputError, match="width_segments"):
        clean_door_labels(np.zeros(len(loop), dtype=bool), loop, width_segments=0)
    with pytest.raises(InvalidInputError, match="outside"):
        loop_labels_to_door_masks(np.zeros(len(loop), dtype=bool), loop, 8)


def test_random_labels_give_fixed_width_doors_on_straight_walls() -> None:
    rng = np.random.default_rng(5)
    for _ in range(50):
        room = rng.random((10, 10)) < 0.6
        room[3:7, 3:7] = True
        loop = extract_boundary_loop(room)
        m = len(loop)
        corner_before = np.roll(loop.is_corner_after, 1)
        out = clean_door_labels(rng.random(m) < 0.3, loop)
        np.testing.assert_array_equal(clean_door_labels(out, loop), out)  # idempotent
        if out.all() or not out.any():
            continue
        start = int(np.argmin(out))  # a wall node: no door wraps past it
        d = np.roll(out, -start)
        edges = np.diff(np.concatenate([[0], d.astype(np.int8), [0]]))
        for s, e in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0], strict=True):
            ks = (np.arange(s, e) + start) % m
            assert 2 <= e - s <= 4
            assert not corner_before[ks[1:]].any()  # no corner inside a door
            if e - s < 4:  # shorter only when the door fills its whole straight wall
                assert corner_before[ks[0]] and loop.is_corner_after[ks[-1]]


# ---------------------------------------------------------------------------------------------- endpoints


def test_endpoint_door_on_the_nearest_wall() -> None:
    loop = extract_boundary_loop(_room(), 0.25)
    # a point 0.3 m inside the top wall (row 1 at y = 0.25 m), above column 8
    d = endpoint_door_labels(loop, np.array([[8.5 * 0.25, 0.25 + 0.3]]), 1.0)
    assert _door_set(d) in ({_k(loop, HORIZONTAL, 1, 8), _k(loop, HORIZONTAL, 1, j)} for j in (7, 9))
    kept = clean_door_labels(d, loop, 4)
    assert int(kept.sum()) == 4 and all(loop.orientation[np.nonzero(kept)[0]] == HORIZONTAL)


def test_endpoint_door_beyond_the_radius_is_none() -> None:
    loop = extract_boundary_loop(_room(), 0.25)
    assert not endpoint_door_labels(loop, np.array([[2.0, 1.8]]), 0.5).any()


def test_endpoint_door_skips_a_one_segment_step() -> None:
    room = _room()
    room[13, 5] = True  # a one-cell bump: its bottom wall h[14, 5] is a straight run of one segment
    loop = extract_boundary_loop(room, 0.25)
    bump = _k(loop, HORIZONTAL, 14, 5)
    point = np.array([[5.5 * 0.25, 14 * 0.25 + 0.05]])  # just below the bump's wall
    d = endpoint_door_labels(loop, point, 1.0)
    assert not d[bump] and int(d.sum()) == 2
    assert clean_door_labels(d, loop, 4).sum() == 4
