"""Step detection and step length: known answers on tiny synthetic signals."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import signal

from w2m_core.odometry import (
    PdrParams,
    detect_steps,
    gait_periodicity,
    lowpass,
    weinberg_step_length,
)

RATE_HZ = 50.0
T_S = np.arange(0.0, 10.0, 1.0 / RATE_HZ)
# the detector before the adaptive one: fixed 1.0 m/s^2 height and prominence, lone peaks kept
FIXED = PdrParams(step_floor_peak_mps2=1.0, step_floor_prominence_mps2=1.0, min_bout_steps=1)


def test_sinusoid_gives_one_step_per_period() -> None:
    t = np.arange(0.0, 10.0, 1.0 / RATE_HZ)
    peaks = detect_steps(3.0 * np.sin(2 * np.pi * 2.0 * t), RATE_HZ)
    assert len(peaks) == 20
    np.testing.assert_allclose(np.diff(t[peaks]), 0.5, atol=0.021)


def test_zero_signal_gives_no_steps() -> None:
    assert len(detect_steps(np.zeros(500), RATE_HZ)) == 0


def test_cadence_cap() -> None:
    t = np.arange(0.0, 4.0, 1.0 / RATE_HZ)
    fast = 3.0 * np.sin(2 * np.pi * 5.0 * t)  # 5 Hz: faster than 1 / 0.3 s
    assert len(detect_steps(fast, RATE_HZ, PdrParams(lowpass_hz=10.0))) <= 4.0 / 0.3 + 1


def test_weinberg_known_amplitude() -> None:
    # a span of 16 m/s^2 has a fourth root of 2
    np.testing.assert_allclose(
        weinberg_step_length(np.array([8.0, 0.5]), np.array([-8.0, 0.5]), 0.4), [0.8, 0.0]
    )


def test_gait_periodicity_known_values() -> None:
    idx = np.array([100, 250, 400])
    sine = np.sin(2 * np.pi * 2.0 * T_S)  # period 0.5 s = 25 samples, inside the 0.3-1.0 s lags
    np.testing.assert_allclose(gait_periodicity(sine, idx, RATE_HZ, 3.0, 0.3, 1.0), 1.0, atol=1e-9)
    assert gait_periodicity(np.zeros(500), idx, RATE_HZ, 3.0, 0.3, 1.0).tolist() == [-1.0] * 3
    noise = np.random.default_rng(0).standard_normal(500)
    assert np.all(gait_periodicity(noise, idx, RATE_HZ, 3.0, 0.3, 1.0) < 0.35)
    # a window too short for the lags
    assert gait_periodicity(sine[:10], np.array([5]), RATE_HZ, 3.0, 0.3, 1.0).tolist() == [-1.0]
    assert gait_periodicity(sine, np.zeros(0, dtype=np.int64), RATE_HZ, 3.0, 0.3, 1.0).shape == (0,)


def test_slow_small_steps_are_found() -> None:
    """A 1.2 Hz gait of 0.8 m/s^2 peak to peak: every step; the fixed 1.0 m/s^2 threshold finds none."""
    slow = -0.4 * np.cos(2 * np.pi * 1.2 * T_S)
    peaks = detect_steps(slow, RATE_HZ)
    assert len(peaks) == 12
    np.testing.assert_allclose(np.diff(T_S[peaks]), 1.0 / 1.2, atol=0.021)
    assert len(detect_steps(slow, RATE_HZ, FIXED)) == 0
    # under the floor (0.5 m/s^2 prominence): not a step
    assert len(detect_steps(0.2 * slow, RATE_HZ)) == 0


def test_small_peaks_among_large_steps_are_not_steps() -> None:
    """The closing shuffle after brisk steps: prominent enough for the floor, small against its context."""
    big = 3.0 * np.sin(2 * np.pi * 2.0 * T_S) * (T_S < 5.0)
    shuffle = 0.45 * np.sin(2 * np.pi * 1.6 * (T_S - 5.0)) * ((T_S >= 5.0) & (T_S < 8.0))
    peaks = detect_steps(big + shuffle, RATE_HZ)
    assert len(peaks) == 10  # the ten large steps only
    assert T_S[peaks].max() < 5.0
    # alone, the same shuffle is a slow gait (its first crest has no trough before it)
    assert len(detect_steps(shuffle, RATE_HZ)) == 4


def test_a_lone_bump_is_not_a_step() -> None:
    """One large bump (a phone lifted out of a pocket) is not walking; with min_bout_steps=1 it is."""
    bump = 1.6 * np.exp(-0.5 * ((T_S - 5.0) / 0.15) ** 2)
    assert len(detect_steps(bump, RATE_HZ)) == 0
    assert len(detect_steps(bump, RATE_HZ, replace(PdrParams(), min_bout_steps=1))) == 1
    two = bump + 1.6 * np.exp(-0.5 * ((T_S - 5.8) / 0.15) ** 2)  # two steps 0.8 s apart: a bout
    assert len(detect_steps(two, RATE_HZ)) == 2


def test_aperiodic_small_motion_is_not_a_step() -> None:
    """Hand fiddling: a sum of incommensurate slow sines, as strong as slow steps but not periodic."""
    fiddle = 0.25 * (np.sin(2 * np.pi * 0.37 * T_S) + np.sin(2 * np.pi * 0.91 * T_S + 1.0))
    fiddle += 0.25 * np.sin(2 * np.pi * 1.73 * T_S + 2.0)
    periodic_only = replace(PdrParams(), min_bout_steps=1)
    no_periodicity = replace(periodic_only, step_min_periodicity=-1.0)
    assert len(detect_steps(fiddle, RATE_HZ, no_periodicity)) > 0  # the amplitude tests alone pass some
    assert len(detect_steps(fiddle, RATE_HZ, periodic_only)) == 0


def test_fixed_thresholds_reproduce_the_former_detector() -> None:
    """Floors equal to the ceilings and lone peaks kept: peaks above 1.0 m/s^2 height and prominence."""
    rng = np.random.default_rng(3)
    x = 2.0 * np.sin(2 * np.pi * 1.8 * T_S) * (1.0 + 0.4 * rng.standard_normal(T_S.size).cumsum() / 30)
    x += 0.3 * rng.standard_normal(T_S.size)
    f = lowpass(x, RATE_HZ, 2.5, 2)
    expected, _ = signal.find_peaks(f, height=1.0, distance=15, prominence=1.0)
    np.testing.assert_array_equal(detect_steps(x, RATE_HZ, FIXED), expected)


def test_shifting_the_signal_shifts_the_steps() -> None:
    """Shifting the signal by whole samples shifts the steps by the same samples."""
    slow = -0.6 * np.cos(2 * np.pi * 1.4 * T_S)
    padded = np.r_[np.zeros(40), slow]
    np.testing.assert_array_equal(detect_steps(padded, RATE_HZ), detect_steps(slow, RATE_HZ) + 40)
