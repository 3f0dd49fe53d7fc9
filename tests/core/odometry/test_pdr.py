"""Pedestrian dead reckoning: known answers on tiny synthetic signals, simulated slow walks and
standing still, and a regression on the real ILC recordings."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.odometry import (
    PdrParams,
    Steps,
    detect_steps,
    dominant_axis_rad,
    fixed_stride_walk,
    pdr_steps,
    pdr_walk,
    regularize_headings,
    steps_to_track,
    steps_to_walk,
    weinberg_step_length,
)
from w2m_core.odometry._pdr import gait_periodicity, running_std
from w2m_core.recordings._android import ImuLog, read_android_log
from w2m_core.synth.imu import ImuSimParams, simulate_imu
from w2m_core.types import Walk

G = 9.80665
RATE_HZ = 50.0
ILC = Path(__file__).resolve().parents[4] / "shared" / "data" / "ilc-site1"
# the detector before the adaptive one: fixed 1.0 m/s^2 height and prominence, lone peaks kept
FIXED = PdrParams(step_floor_peak_mps2=1.0, step_floor_prominence_mps2=1.0, min_bout_steps=1)


def _synthetic_log(
    tmp_path: Path,
    duration_s: float = 10.0,
    step_hz: float = 2.0,
    amplitude_mps2: float = 3.0,
    yaw_rad: float = 0.3,
    rotation_vector: bool = True,
) -> ImuLog:
    """A phone lying flat, its top toward ``yaw_rad + pi/2`` ... rotated by yaw about the vertical."""
    t_ms = 1.6e12 + np.arange(0.0, duration_s * 1000.0, 1000.0 / RATE_HZ)
    t = (t_ms - t_ms[0]) / 1000.0
    acc_z = G + amplitude_mps2 * np.sin(2 * np.pi * step_hz * t)
    lines = []
    qz = np.sin(yaw_rad / 2)
    for k, ms in enumerate(t_ms):
        lines.append(f"{ms:.0f}\tTYPE_ACCELEROMETER\t0.0\t0.0\t{float(acc_z[k])!r}\t3")
        lines.append(f"{ms:.0f}\tTYPE_GYROSCOPE\t0.0\t0.0\t0.0\t3")
        if rotation_vector:
            lines.append(f"{ms:.0f}\tTYPE_ROTATION_VECTOR\t0.0\t0.0\t{float(qz)!r}\t3")
    lines.append(f"{t_ms[0]:.0f}\tTYPE_WAYPOINT\t100\t100")  # never used
    p = tmp_path / "synthetic.txt"
    p.write_text("\n".join(lines) + "\n")
    return read_android_log(p, on_backwards="sort")


def test_sinusoid_gives_one_step_per_period() -> None:
    t = np.arange(0.0, 10.0, 1.0 / RATE_HZ)
    peaks = detect_steps(3.0 * np.sin(2 * np.pi * 2.0 * t), RATE_HZ)
    assert len(peaks) == 20
    np.testing.assert_allclose(np.diff(t[peaks]), 0.5, atol=0.021)


def test_zero_motion_gives_no_steps(tmp_path: Path) -> None:
    assert len(detect_steps(np.zeros(500), RATE_HZ)) == 0
    log = _synthetic_log(tmp_path, amplitude_mps2=0.0)
    assert pdr_steps(log).n_steps == 0
    for dense in (True, False):
        walk = pdr_walk(log, PdrParams(dense_track=dense))
        assert walk.n_samples == 2 or dense
        assert walk.length_m == 0.0
        assert not np.any(walk.xy_m)
        assert walk.t_s[0] == log.accelerometer.t_s[0]
        assert walk.t_s[-1] == log.accelerometer.t_s[-1]


def test_cadence_cap() -> None:
    t = np.arange(0.0, 4.0, 1.0 / RATE_HZ)
    fast = 3.0 * np.sin(2 * np.pi * 5.0 * t)  # 5 Hz: faster than 1 / 0.3 s
    assert len(detect_steps(fast, RATE_HZ, PdrParams(lowpass_hz=10.0))) <= 4.0 / 0.3 + 1


def test_weinberg_known_amplitude() -> None:
    # a span of 16 m/s^2 has a fourth root of 2
    np.testing.assert_allclose(
        weinberg_step_length(np.array([8.0, 0.5]), np.array([-8.0, 0.5]), 0.4), [0.8, 0.0]
    )


@pytest.mark.parametrize("rotation_vector", [True, False])
def test_constant_heading_gives_a_straight_walk(tmp_path: Path, rotation_vector: bool) -> None:
    yaw = 0.3
    log = _synthetic_log(tmp_path, yaw_rad=yaw, rotation_vector=rotation_vector)
    params = PdrParams(manhattan=False)
    steps = pdr_steps(log, params)
    assert steps.n_steps == 20
    walk = pdr_walk(log, params)
    d = np.diff(walk.xy_m, axis=0)
    d = d[np.linalg.norm(d, axis=1) > 0]
    ang = np.arctan2(d[:, 1], d[:, 0])
    np.testing.assert_allclose(ang, ang[0], atol=1e-6)  # straight
    if rotation_vector:  # the phone's top points to yaw + 90 degrees from east
        assert ang[0] == pytest.approx(yaw + np.pi / 2, abs=1e-6)
    # Weinberg length of each step from the filtered amplitude, all equal in the steady state
    inner = steps.length_m[2:-2]
    np.testing.assert_allclose(inner, inner[0], rtol=1e-2)
    span = (inner[0] / params.weinberg_k) ** 4
    assert 4.0 < span < 6.5  # a 2 Hz sine of amplitude 3 after the 2.5 Hz low-pass
    assert walk.t_s[-1] == pytest.approx(log.accelerometer.t_s[-1])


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


def test_dense_track_agrees_with_steps_on_a_straight_walk(tmp_path: Path) -> None:
    log = _synthetic_log(tmp_path, yaw_rad=0.3)
    params = PdrParams(manhattan=False)
    dense = pdr_walk(log, replace(params, track_rate_hz=RATE_HZ))  # every grid sample kept
    sparse = pdr_walk(log, replace(params, dense_track=False))
    steps = pdr_steps(log, params)
    assert dense.n_samples > sparse.n_samples
    assert dense.length_m == pytest.approx(sparse.length_m, rel=1e-9)
    for k in range(2):
        np.testing.assert_allclose(
            np.interp(steps.t_s, dense.t_s, dense.xy_m[:, k]),
            np.interp(steps.t_s, sparse.t_s, sparse.xy_m[:, k]),
            atol=1e-9,
        )


def test_fixed_stride_walk(tmp_path: Path) -> None:
    log = _synthetic_log(tmp_path)
    walk = fixed_stride_walk(log, stride_m=0.7)
    assert walk.length_m == pytest.approx(20 * 0.7)
    with pytest.raises(InvalidInputError):
        fixed_stride_walk(log, stride_m=0.0)


def test_regularisation_snaps_near_headings_and_keeps_far_ones() -> None:
    h = np.deg2rad([3.0, 30.0, -88.0, 183.0])
    out = np.rad2deg(regularize_headings(h, axis_rad=0.0, threshold_deg=10.0))
    np.testing.assert_allclose(out, [0.0, 30.0, -90.0, 180.0], atol=1e-9)
    soft = np.rad2deg(regularize_headings(h, axis_rad=0.0, threshold_deg=10.0, strength=0.5))
    np.testing.assert_allclose(soft, [1.5, 30.0, -89.0, 181.5], atol=1e-9)
    assert regularize_headings(np.zeros(0)).shape == (0,)


def test_dominant_axis_estimated_from_the_walk() -> None:
    axis = np.deg2rad(20.0)
    h = axis + np.deg2rad([0, 0, 90, 90, 180, 270, 2, -2])
    assert np.rad2deg(dominant_axis_rad(h)) == pytest.approx(20.0, abs=1e-9)
    h3 = np.r_[h, axis + np.deg2rad(3.0)]
    out = regularize_headings(h3, threshold_deg=10.0)
    assert np.rad2deg(out[-1] - axis) == pytest.approx(0.0, abs=0.5)


def test_manhattan_is_used_by_pdr_walk(tmp_path: Path) -> None:
    log = _synthetic_log(tmp_path, yaw_rad=np.deg2rad(3.0))
    straight = pdr_walk(log, PdrParams(manhattan=True))
    raw = pdr_walk(log, PdrParams(manhattan=False))
    # a single heading is its own dominant axis: regularisation leaves a straight walk unchanged
    np.testing.assert_allclose(straight.xy_m, raw.xy_m, atol=1e-9)


def test_bad_params() -> None:
    with pytest.raises(InvalidInputError):
        PdrParams(weinberg_k=0.0)
    with pytest.raises(InvalidInputError):
        PdrParams(manhattan_strength=2.0)
    with pytest.raises(InvalidInputError):
        PdrParams(min_step_interval_s=0.0)
    with pytest.raises(InvalidInputError, match="max_step_interval_s"):
        PdrParams(max_step_interval_s=0.3)
    with pytest.raises(InvalidInputError, match="floor"):
        PdrParams(step_floor_prominence_mps2=1.5)  # above its ceiling step_min_prominence_mps2
    with pytest.raises(InvalidInputError, match="floor"):
        PdrParams(step_floor_peak_mps2=-0.1)
    with pytest.raises(InvalidInputError):
        PdrParams(step_relative_prominence=-1.0)
    with pytest.raises(InvalidInputError):
        PdrParams(step_energy_window_s=0.0)
    with pytest.raises(InvalidInputError):
        PdrParams(step_min_periodicity=1.5)
    with pytest.raises(InvalidInputError, match="min_bout_steps"):
        PdrParams(min_bout_steps=0)


# ---- the adaptive detector on tiny signals ---------------------------------------------------------

T_S = np.arange(0.0, 10.0, 1.0 / RATE_HZ)


def test_running_std_known_values() -> None:
    np.testing.assert_allclose(running_std(np.full(20, 3.0), 5), 0.0, atol=1e-12)
    square = np.tile([1.0, -1.0], 50)  # std 1 over any even window
    np.testing.assert_allclose(running_std(square, 10)[10:-10], 1.0, atol=1e-12)
    np.testing.assert_allclose(running_std(np.arange(10.0), 1), 0.0, atol=1e-12)  # one sample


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
    from scipy import signal

    from w2m_core.odometry._pdr import lowpass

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


# ---- simulated slow walks and standing still ---------------------------------------------------------

# the simulator's walker with its cadence fixed (1.75 sqrt(v) Hz, at least 1.2 Hz); the step
# amplitude still varies per walker and per step, and the default noise, biases and fiddling apply
SLOW_WALKER = ImuSimParams(walker_cadence_scale_range=(1.0, 1.0), cadence_jitter_frac=0.0)


def _straight_walk(speed_mps: float, length_m: float = 12.0) -> Walk:
    t = np.arange(0.0, length_m / speed_mps + 1e-9, 0.05)
    return Walk(t, np.c_[t * speed_mps, np.zeros_like(t)])


@pytest.mark.parametrize("rate_hz", [30.0, 100.0])
@pytest.mark.parametrize("speed_mps", [0.5, 0.6, 0.7])
def test_slow_simulated_walk_counts_its_steps(speed_mps: float, rate_hz: float) -> None:
    walk = _straight_walk(speed_mps)
    expected = max(1.2, 1.75 * math.sqrt(speed_mps)) * walk.duration_s  # cadence * duration
    for seed in range(2):
        log = simulate_imu(walk, np.random.default_rng(seed), replace(SLOW_WALKER, rate_hz=rate_hz))
        steps = pdr_steps(log)
        assert abs(steps.n_steps - expected) <= 2.0
        assert pdr_walk(log).length_m == pytest.approx(walk.length_m, rel=0.15)
        assert pdr_steps(log, FIXED).n_steps < 0.5 * expected  # what the fixed threshold found


@pytest.mark.parametrize("rate_hz", [30.0, 50.0, 100.0])
def test_standing_still_gives_no_steps(rate_hz: float) -> None:
    """30 s of a hand-held phone: fiddling, taken out of a pocket at the start and put back at the end."""
    t = np.arange(0.0, 1.0, 0.1)
    still = Walk(t, np.zeros((t.size, 2)))
    params = replace(
        ImuSimParams(),
        rate_hz=rate_hz,
        pocket_prob=1.0,
        still_start_range_s=(15.0, 15.0),
        still_end_range_s=(15.0, 15.0),
    )
    counts, fixed = [], []
    for seed in range(5):
        log = simulate_imu(still, np.random.default_rng(seed), params)
        counts.append(pdr_steps(log).n_steps)
        fixed.append(pdr_steps(log, FIXED).n_steps)
    assert sum(counts) <= 2
    assert sum(fixed) >= 5  # the fixed threshold took the pocket moves for steps


# ---- the real recordings -----------------------------------------------------------------------------


def _rigid_rmse_m(walk: Walk, t_s: NDArray[np.float64], xy_m: NDArray[np.float64]) -> float:
    """RMSE at the waypoints after the least-squares rigid fit (as benchmarks/eval_ilc_odometry.py)."""
    p = np.c_[np.interp(t_s, walk.t_s, walk.xy_m[:, 0]), np.interp(t_s, walk.t_s, walk.xy_m[:, 1])]
    a, b = p - p.mean(axis=0), xy_m - xy_m.mean(axis=0)
    h = a.T @ b
    th = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    r = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return float(np.sqrt(np.mean(np.sum((a @ r.T - b) ** 2, axis=1))))


def test_ilc_recordings_keep_their_accuracy() -> None:
    """The adaptive detector finds the ILC surveyors' steps as the fixed one did, and as accurately."""
    files = sorted(ILC.glob("F[12]/path_data_files/*.txt*"))
    if not files:
        pytest.skip(f"no ILC recordings under {ILC}")
    rmse: dict[str, list[float]] = {"F1": [], "F2": []}
    n_new = n_fixed = 0
    for f in files:
        log = read_android_log(f)
        wp = log.waypoints
        if wp.n_points < 3:
            continue
        rmse[f.parts[-3]].append(_rigid_rmse_m(pdr_walk(log), wp.t_s, wp.xy_m))
        n_new += pdr_steps(log).n_steps
        n_fixed += pdr_steps(log, FIXED).n_steps
    assert len(rmse["F1"]) == 13 and len(rmse["F2"]) == 11
    assert abs(n_new - n_fixed) <= 0.01 * n_fixed
    # medians measured with the dense track: 1.16 m (F1) and 1.20 m (F2, held out); with one sample
    # per step 1.14 and 1.14 m (means over the 24 files 1.276 and 1.275 m); the target: 2.0 m
    assert float(np.median(rmse["F1"])) < 1.25
    assert float(np.median(rmse["F2"])) < 1.3
