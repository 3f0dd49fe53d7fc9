"""Where simulated walks begin and end: on the door line, further inside, or mid-room."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import LineString

from w2m_core.errors import InvalidInputError
from w2m_core.synth.walks import WalkEndParams, vary_walk_ends
from w2m_core.types import Walk

DOOR = LineString([(0.5, 0.0), (1.5, 0.0)])
"""A 1 m door on the wall y = 0; the room lies at y > 0."""


def _straight_walk(n: int = 100) -> Walk:
    """From 0.125 m in front of the door (the planners' door cell) straight in at 0.8 m/s, 10 Hz, 8 m."""
    return Walk(np.arange(n) * 0.1, np.c_[np.full(n, 1.0), 0.125 + 0.08 * np.arange(n)])


def _rng() -> np.random.Generator:
    return np.random.default_rng(0)


def test_a_door_end_moves_onto_the_door_line() -> None:
    w = _straight_walk()
    v = vary_walk_ends(w, [DOOR], _rng(), WalkEndParams(door_line_prob=1.0, mid_room_prob=0.0))
    assert v.xy_m[0].tolist() == [1.0, 0.0]
    assert np.allclose(v.xy_m[-1], w.xy_m[-1])  # the far end is no door end: unchanged
    steps = np.hypot(*np.diff(v.xy_m, axis=0).T)
    assert steps.max() == pytest.approx(0.08, abs=1e-9)  # the new first step keeps the walk's pace
    assert v.t_s[0] == 0.0 and np.all(np.diff(v.t_s) > 0)


def test_a_door_end_is_trimmed_further_inside() -> None:
    """Inset drawn in [0.3, 0.3] m: the walk now starts at the first sample at least 0.3 m of path in."""
    w = _straight_walk()
    p = WalkEndParams(door_line_prob=0.0, inset_range_m=(0.3, 0.3), mid_room_prob=0.0)
    v = vary_walk_ends(w, [DOOR], _rng(), p)
    assert v.xy_m[0, 1] == pytest.approx(0.125 + 0.32)  # samples every 0.08 m: the 5th is 0.32 m in
    assert v.t_s[0] == 0.0


def test_a_mid_room_end_is_cut_back_at_both_ends() -> None:
    w = _straight_walk()
    p = WalkEndParams(mid_room_prob=1.0, mid_room_trim_range_m=(1.0, 1.0), min_keep_m=1.0)
    v = vary_walk_ends(w, [DOOR], _rng(), p)
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(w.xy_m, axis=0).T))]
    assert v.xy_m[0, 1] == pytest.approx(w.xy_m[int(np.argmax(arc >= 1.0)), 1])
    assert v.xy_m[-1, 1] == pytest.approx(w.xy_m[int(np.nonzero(arc <= arc[-1] - 1.0)[0][-1]), 1])


def test_no_trim_leaves_less_than_the_minimum_path() -> None:
    w = _straight_walk(20)  # 1.52 m of path
    p = WalkEndParams(mid_room_prob=1.0, mid_room_trim_range_m=(1.0, 1.0), min_keep_m=4.0)
    v = vary_walk_ends(w, [DOOR], _rng(), p)
    assert np.array_equal(v.xy_m, w.xy_m)


def test_an_end_far_from_every_door_keeps_its_place() -> None:
    w = _straight_walk()
    far = LineString([(10.0, 20.0), (11.0, 20.0)])
    v = vary_walk_ends(w, [far], _rng(), WalkEndParams(door_line_prob=1.0, mid_room_prob=0.0))
    assert np.array_equal(v.xy_m, w.xy_m)


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(InvalidInputError):
        WalkEndParams(door_line_prob=1.5)
    with pytest.raises(InvalidInputError):
        WalkEndParams(inset_range_m=(0.4, 0.1))
