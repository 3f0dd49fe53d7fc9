"""Pedestrian dead reckoning: known answers on tiny synthetic signals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.odometry import (
    PdrParams,
    detect_steps,
    dominant_axis_rad,
    fixed_stride_walk,
    pdr_steps,
    pdr_walk,
    regularize_headings,
    weinberg_step_length,
)
from w2m_core.recordings._android import ImuLog, read_android_log

G = 9.80665
RATE_HZ = 50.0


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
    walk = pdr_walk(log)
    assert walk.n_samples == 2
    assert walk.length_m == 0.0
    assert walk.t_s[0] == pytest.approx(log.accelerometer.t_s[0])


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
