"""Walls moved onto the walk's ends: exact masks on a hand-made room."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.postprocess import snap_walls_to_points

C = 0.25


def _room() -> np.ndarray:
    """Rows 10..29, columns 10..29 inside: a 5 x 5 m room, walls at y = 2.5 and 7.5 m, x = 2.5, 7.5 m."""
    m = np.zeros((40, 40), bool)
    m[10:30, 10:30] = True
    return m


def test_a_wall_two_cells_beyond_a_walk_end_moves_onto_it() -> None:
    """The end at (5.1, 6.9): cell (27, 20); the top wall lies 2 cells beyond. The whole straight run
    (columns 10..29) moves down by those 2 rows: rows 28 and 29 leave the room."""
    out = snap_walls_to_points(_room(), np.array([[5.1, 6.9]]), np.zeros((40, 40), bool), C, 0.75)
    expected = _room()
    expected[28:30, :] = False
    assert np.array_equal(out, expected)


def test_walls_too_far_at_the_end_or_walked_beyond_stay() -> None:
    room = _room()
    none = np.zeros((40, 40), bool)
    # 1.6 m from the nearest wall: beyond max_shift_m
    assert np.array_equal(snap_walls_to_points(room, np.array([[5.1, 5.9]]), none, C, 0.75), room)
    # the end's cell touches the wall: nothing to move
    assert np.array_equal(snap_walls_to_points(room, np.array([[5.1, 7.4]]), none, C, 0.75), room)
    # the walk went along the top wall elsewhere: the run is not moved over it
    walked = none.copy()
    walked[29, 12] = True
    assert np.array_equal(snap_walls_to_points(room, np.array([[5.1, 6.9]]), walked, C, 0.75), room)
    # an end outside the room moves nothing
    assert np.array_equal(snap_walls_to_points(room, np.array([[0.5, 0.5]]), none, C, 0.75), room)


def test_only_the_straight_run_of_the_nearest_wall_moves() -> None:
    """An L: the top wall of the right arm (row 24 up) is a run of columns 20..29 only."""
    room = _room()
    room[25:30, 20:30] = False  # the top-right corner cut out: the right part's top wall is at row 25
    out = snap_walls_to_points(room, np.array([[6.1, 5.9]]), np.zeros((40, 40), bool), C, 0.75)
    expected = room.copy()
    expected[24, 20:30] = False  # cell (23, 24) is the end's; one row beyond it moves
    assert np.array_equal(out, expected)


def test_bad_inputs() -> None:
    with pytest.raises(InvalidInputError, match="max_shift_m"):
        snap_walls_to_points(_room(), np.zeros((1, 2)), np.zeros((40, 40), bool), C, -1.0)
    with pytest.raises(InvalidInputError, match="one"):
        snap_walls_to_points(_room(), np.zeros((1, 2)), np.zeros((4, 4), bool), C)
