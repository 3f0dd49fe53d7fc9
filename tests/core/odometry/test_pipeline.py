"""Pedestrian dead reckoning end to end: synthetic logs, simulated slow walks and standing still,
and a regression on the real ILC recordings."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.odometry import PdrParams, fixed_stride_walk, pdr_steps, pdr_walk
from w2m_core.recordings import read_android_log
from w2m_core.synth.imu import ImuSimParams, simulate_imu
from w2m_core.types import ImuLog, Walk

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


def test_zero_motion_gives_no_steps(tmp_path: Path) -> None:
    log = _synthetic_log(tmp_path, amplitude_mps2=0.0)
    assert pdr_steps(log).n_steps == 0
    for dense in (True, False):
        walk = pdr_walk(log, PdrParams(dense_track=dense))
        assert walk.n_samples == 2 or dense
        assert walk.length_m == 0.0
        assert not np.any(walk.xy_m)
        assert walk.t_s[0] == log.accelerometer.t_s[0]
        assert walk.t_s[-1] == log.accelerometer.t_s[-1]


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


def test_manhattan_is_used_by_pdr_walk(tmp_path: Path) -> None:
    log = _synthetic_log(tmp_path, yaw_rad=np.deg2rad(3.0))
    straight = pdr_walk(log, PdrParams(manhattan=True))
    raw = pdr_walk(log, PdrParams(manhattan=False))
    # a single heading is its own dominant axis: regularisation leaves a straight walk unchanged
    np.testing.assert_allclose(straight.xy_m, raw.xy_m, atol=1e-9)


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
