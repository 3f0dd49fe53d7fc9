"""Steps to a walk: the dense track along the instantaneous heading and one sample per step."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.odometry import Steps, steps_to_track, steps_to_walk


def test_track_follows_a_turn_within_a_step() -> None:
    """One 1 m step while the heading sweeps east to north: the track bends, the chord does not."""
    t = np.arange(11) / 10.0
    h = np.linspace(0.0, np.pi / 2, 11)
    steps = Steps(np.array([1.0]), np.array([1.0]), np.array([np.pi / 4]), 0.0, 1.0)
    track = steps_to_track(steps, t, h, spread_s=1.0)
    # ten shares of 0.1 m, at the headings of samples 1..10
    expected = 0.1 * np.array([np.cos(h[1:]).sum(), np.sin(h[1:]).sum()])
    np.testing.assert_allclose(track.xy_m[-1], expected, atol=1e-12)
    assert track.length_m == pytest.approx(1.0)
    np.testing.assert_allclose(steps_to_walk(steps).xy_m[-1], [np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)


def test_track_keeps_still_through_a_pause() -> None:
    """Two steps 3 s apart, spread over at most 0.5 s: still until 0.5 s before the second."""
    t = np.arange(0, 51) / 10.0  # 0..5 s at 10 Hz
    steps = Steps(np.array([1.0, 4.0]), np.array([0.6, 0.8]), np.zeros(2), 0.0, 5.2)
    track = steps_to_track(steps, t, np.zeros(51), spread_s=0.5, rate_hz=10.0)
    x = track.xy_m[:, 0]
    np.testing.assert_allclose(x[(track.t_s >= 1.0) & (track.t_s <= 3.5 + 1e-9)], 0.6, atol=1e-12)
    assert x[track.t_s == 0.5][0] == pytest.approx(0.0)  # the first step starts 0.5 s before its peak
    np.testing.assert_allclose(x[track.t_s >= 4.0], 1.4, atol=1e-12)
    assert track.t_s[-1] == 5.2  # the recording's end, standing
    # at the step times the track is where one sample per step puts the walker
    per_step = steps_to_walk(steps)
    np.testing.assert_allclose(
        np.interp([1.0, 4.0], track.t_s, x), np.interp([1.0, 4.0], per_step.t_s, per_step.xy_m[:, 0])
    )


def test_track_rejects_bad_input() -> None:
    t = np.arange(10) / 10.0
    steps = Steps(np.array([0.55]), np.array([0.5]), np.zeros(1), 0.0, 0.9)  # not a grid time
    with pytest.raises(InvalidInputError, match="time of t_s"):
        steps_to_track(steps, t, np.zeros(10), spread_s=1.0)
    ok = Steps(np.array([0.5]), np.array([0.5]), np.zeros(1), 0.0, 0.9)
    with pytest.raises(InvalidInputError, match="positive"):
        steps_to_track(ok, t, np.zeros(10), spread_s=0.0)
    with pytest.raises(InvalidInputError, match="same"):
        steps_to_track(ok, t, np.zeros(9), spread_s=1.0)
