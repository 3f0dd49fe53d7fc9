"""Walks planned from at most MAX_PLAN_SAMPLES samples, and the orientation of walks of kilometres."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.grid import MAX_PLAN_SAMPLES, bounded_walk, decimate_walk, dominant_orientation_rad
from w2m_core.pipeline import plan_walks
from w2m_core.types import FramedWalk, Walk, WalkFrame


def _loop(n: int, dt_s: float = 0.1) -> Walk:
    """``n`` samples round a 5 m x 4 m rectangle at 1.2 m/s."""
    s = (np.arange(n) * 1.2 * dt_s) % 18.0
    x = np.select([s < 5, s < 9, s < 14], [s, 5.0, 14.0 - s], 0.0)
    y = np.select([s < 5, s < 9, s < 14], [0.0, s - 5.0, 4.0], 18.0 - s)
    return Walk(np.arange(n) * dt_s, np.c_[x + 5.0, y + 5.0])


def test_decimation_keeps_every_kth_sample_and_the_last() -> None:
    w = _loop(50_001)
    thin = decimate_walk(w, 20_000)
    # k = ceil(50 000 / 19 999) = 3: samples 0, 3, ..., 49 998 and the last, 50 000
    assert thin.n_samples == 16_668
    np.testing.assert_array_equal(thin.t_s[:3], w.t_s[[0, 3, 6]])
    np.testing.assert_array_equal(thin.t_s[-2:], w.t_s[[49_998, 50_000]])
    np.testing.assert_array_equal(thin.xy_m[-1], w.xy_m[-1])


@pytest.mark.parametrize("n", [20_001, 20_002, 39_999, 40_000, 123_457, 2_000_000])
def test_decimated_walks_fit_the_limit(n: int) -> None:
    w = Walk(np.arange(n, dtype=np.float64), np.zeros((n, 2)))
    thin = decimate_walk(w)
    assert 2 <= thin.n_samples <= MAX_PLAN_SAMPLES
    assert thin.t_s[0] == 0.0 and thin.t_s[-1] == n - 1


def test_a_walk_within_the_limit_is_planned_from_every_sample() -> None:
    w = _loop(MAX_PLAN_SAMPLES)
    assert decimate_walk(w) is w
    framed = FramedWalk(w, WalkFrame(north_up=True))
    assert bounded_walk(framed) is framed


def test_a_framed_walk_keeps_its_frame() -> None:
    framed = FramedWalk(_loop(30_000), WalkFrame(north_up=True))
    thin = bounded_walk(framed)
    assert isinstance(thin, FramedWalk) and thin.frame == framed.frame
    assert thin.walk.n_samples <= MAX_PLAN_SAMPLES


def test_max_samples_below_two_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="max_samples=1"):
        decimate_walk(_loop(10), 1)


def test_a_long_walk_is_planned_as_its_thinned_copy() -> None:
    w = _loop(60_000)  # 100 minutes at 10 Hz, 7.2 km
    got, want = plan_walks([w]), plan_walks([decimate_walk(w)])
    assert np.array_equal(got.grid.cells, want.grid.cells) and got.footprint.equals(want.footprint)
    assert got.walks_grid[0].n_samples == 15_001  # k = ceil(59 999 / 19 999) = 4


@pytest.mark.parametrize("theta_deg", [0.0, 12.5, -31.0, 44.0])
def test_orientation_of_a_walk_of_kilometres_is_found_from_binned_votes(theta_deg: float) -> None:
    w = _loop(30_000)  # 3.6 km: more than 20 000 straight stretches, so the votes are binned
    a = np.deg2rad(theta_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    got = np.rad2deg(dominant_orientation_rad(w.xy_m @ rot.T))
    want = (theta_deg + 45.0) % 90.0 - 45.0
    assert abs(got - want) < 0.02  # the loop's own samples lean 0.012 degrees
    short = np.rad2deg(dominant_orientation_rad(w.xy_m[:1000] @ rot.T))  # 1 200 stretches: exact votes
    assert abs(got - short) < 0.001
