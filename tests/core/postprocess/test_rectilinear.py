import numpy as np
import pytest
from scipy import ndimage

from w2m_core import postprocess
from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import extract_boundary_loop
from w2m_core.postprocess import StraightenParams, corner_count, straighten_walls, wall_runs


def _clean_l(n: int = 20) -> np.ndarray:
    """An L of 6 corners: rows 2..13 x cols 2..15 without the block rows 8..13 x cols 9..15.

    Walls (cells): bottom 14, right 6, inner horizontal 7, inner vertical 6, top 7, left 12.
    """
    m = np.zeros((n, n), dtype=bool)
    m[2:14, 2:16] = True
    m[8:14, 9:16] = False
    return m


def _noisy_l() -> np.ndarray:
    """The clean L with a one-cell bump on the bottom wall, a one-cell notch on the left wall and a
    two-step staircase (three cells cut) at the convex bottom-right corner: 18 corners."""
    m = _clean_l()
    m[1, 6] = True  # bump below the bottom wall
    m[10, 2] = False  # notch in the left wall
    m[2, 14:16] = False  # staircase: two cells off the bottom row ...
    m[3, 15] = False  # ... and one off the row above
    return m


def _square_with_bump() -> np.ndarray:
    """A 4 x 4 square (rows 1..4, cols 1..4) with a one-cell bump at (0, 2), one cell off a corner."""
    m = np.zeros((6, 6), dtype=bool)
    m[1:5, 1:5] = True
    m[0, 2] = True
    return m


def _n_corners(mask: np.ndarray) -> int:
    return int(extract_boundary_loop(mask).is_corner_after.sum())


def _random_room(seed: int, n: int = 32) -> np.ndarray:
    """A union of up to three rectangles (sides >= 6 cells) with 8 boundary cells flipped."""
    rng = np.random.default_rng(seed)
    m = np.zeros((n, n), dtype=bool)
    for _ in range(int(rng.integers(1, 4))):
        i, j = rng.integers(2, 16, 2)
        h, w = rng.integers(6, 14, 2)
        m[i : i + h, j : j + w] = True
    band = np.argwhere(ndimage.binary_dilation(m) & ~ndimage.binary_erosion(m))
    for k in rng.choice(len(band), 8, replace=False):
        m[tuple(band[k])] ^= True
    return m


def test_noisy_l_fixture_has_18_corners() -> None:
    assert corner_count(_clean_l()) == 6
    assert corner_count(_noisy_l()) == 6 + 4 + 4 + 4


@pytest.mark.parametrize("min_run", [2, 3, 4])
def test_noisy_l_becomes_the_clean_l(min_run: int) -> None:
    out = straighten_walls(_noisy_l(), StraightenParams(min_run_cells=min_run))
    np.testing.assert_array_equal(out, _clean_l())
    assert _n_corners(out) == 6


def test_concave_staircase_is_filled_out() -> None:
    m = _clean_l()
    m[8, 9:11] = True  # a two-step staircase in the inner (concave) corner of the L
    m[9, 9] = True
    np.testing.assert_array_equal(straighten_walls(m), _clean_l())


@pytest.mark.parametrize("mask", [_clean_l(), np.pad(np.ones((5, 7), dtype=bool), ((3, 8), (2, 7)))])
def test_clean_polygons_are_unchanged(mask: np.ndarray) -> None:
    np.testing.assert_array_equal(straighten_walls(mask), mask)


def test_bump_next_to_a_corner_is_cut_not_widened() -> None:
    # Cutting the bump (1 cell, 4 corners) beats filling the 1-cell wall part beside it (1 cell,
    # 2 corners), which would grow into a 5 x 4 rectangle.
    expected = np.zeros((6, 6), dtype=bool)
    expected[1:5, 1:5] = True
    np.testing.assert_array_equal(straighten_walls(_square_with_bump()), expected)


def test_keep_cells_stay_inside() -> None:
    # The walker stood on the bump, so the wall moves out to it: the whole bottom row comes in.
    keep = np.zeros((6, 6), dtype=bool)
    keep[0, 2] = True
    expected = np.zeros((6, 6), dtype=bool)
    expected[0:5, 1:5] = True
    np.testing.assert_array_equal(straighten_walls(_square_with_bump(), keep=keep), expected)


def test_keep_cells_are_added() -> None:
    keep = np.zeros((20, 20), dtype=bool)
    keep[10, 1] = True  # just outside the left wall of the L, beside the notch
    out = straighten_walls(_noisy_l(), keep=keep)
    assert out[10, 1]
    assert not (keep & ~out).any()


@pytest.mark.parametrize("min_run", [2, 3, 4])
def test_no_wall_run_shorter_than_min_run(min_run: int) -> None:
    for seed in range(20):
        out = straighten_walls(_random_room(seed), StraightenParams(min_run_cells=min_run))
        runs = wall_runs(out)
        assert min(hi - lo for _, _, lo, hi in runs) >= min_run, seed
        assert len(runs) == corner_count(out)  # one component, no hole, no pinch


def test_result_is_one_component_without_holes() -> None:
    m = _noisy_l()
    m[5, 5] = False  # a hole
    m[17, 17] = True  # a stray cell
    out = straighten_walls(m)
    np.testing.assert_array_equal(out, _clean_l())


def test_min_run_one_only_closes_the_loop() -> None:
    m = _noisy_l()
    m[17, 17] = True
    expected = _noisy_l()
    np.testing.assert_array_equal(straighten_walls(m, StraightenParams(min_run_cells=1)), expected)


def test_room_narrower_than_min_run_is_left() -> None:
    m = np.zeros((8, 8), dtype=bool)
    m[3:5, 1:7] = True  # 2 x 6: its short sides cannot be removed
    np.testing.assert_array_equal(straighten_walls(m, StraightenParams(min_run_cells=3)), m)


def test_zero_iterations_changes_nothing_but_the_loop() -> None:
    out = straighten_walls(_noisy_l(), StraightenParams(max_iterations=0))
    np.testing.assert_array_equal(out, _noisy_l())


def test_empty_mask_raises() -> None:
    with pytest.raises(EmptyGeometryError):
        straighten_walls(np.zeros((8, 8), dtype=bool))


def test_bad_input_raises() -> None:
    with pytest.raises(InvalidInputError):
        straighten_walls(np.ones((4, 5), dtype=bool))
    with pytest.raises(InvalidInputError):
        straighten_walls(np.ones((4, 4), dtype=bool), keep=np.ones((5, 5), dtype=bool))
    with pytest.raises(InvalidInputError):
        StraightenParams(min_run_cells=0)
    with pytest.raises(InvalidInputError):
        StraightenParams(max_iterations=-1)


def test_wall_runs_of_the_l() -> None:
    assert wall_runs(_clean_l()) == [
        (True, 2, 2, 16),
        (False, 2, 2, 14),
        (True, 14, 2, 9),
        (False, 9, 8, 14),
        (True, 8, 9, 16),
        (False, 16, 2, 8),
    ]


def test_exported() -> None:
    assert postprocess.straighten_walls is straighten_walls
    assert "StraightenParams" in postprocess.__all__
