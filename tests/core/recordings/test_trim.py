"""Start/stop trimming of walks and IMU logs: known answers on hand-made signals, and one real log."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.recordings import read_android_log
from w2m_core.recordings._trim import TrimParams, activity_variance, smoothed_speed, trim_imu, trim_walk
from w2m_core.synth.walks import OdometryErrorParams, apply_odometry_error
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Walk, Waypoints

ILC_F1 = Path(__file__).resolve().parents[4] / "shared" / "data" / "ilc-site1" / "F1" / "path_data_files"
G = 9.80665


def _still_walk_still(
    still0_s: float,
    walk_s: float,
    still1_s: float,
    rate_hz: float = 10.0,
    jitter_m: float = 0.01,
    seed: int = 0,
) -> Walk:
    """Stand still, walk an L at 1 m/s, stand still; white jitter while still."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    t = np.arange(0.0, still0_s + walk_s + still1_s + dt / 2, dt)
    tau = np.clip(t - still0_s, 0.0, walk_s)  # metres walked at 1 m/s
    leg = walk_s / 2
    xy = np.stack([np.minimum(tau, leg), np.maximum(tau - leg, 0.0)], axis=1)
    still = (t < still0_s) | (t > still0_s + walk_s)
    xy[still] += rng.normal(0.0, jitter_m, (int(still.sum()), 2))
    return Walk(t + 1000.0, xy)


def test_trim_walk_known_still_head_and_tail() -> None:
    walk = _still_walk_still(3.0, 10.0, 2.0)
    out, rep = trim_walk(walk)
    assert rep.trimmed_start_s == pytest.approx(3.0, abs=0.3)
    assert rep.trimmed_end_s == pytest.approx(2.0, abs=0.3)
    assert rep.n_samples_before == walk.n_samples
    assert rep.n_samples_after == out.n_samples < walk.n_samples
    assert out.t_s[0] == rep.t_start_s and out.t_s[-1] == rep.t_end_s
    assert out.length_m == pytest.approx(10.0, abs=0.5)


@pytest.mark.parametrize("rate_hz", [2.0, 50.0])
def test_trim_walk_other_rates(rate_hz: float) -> None:
    _, rep = trim_walk(_still_walk_still(3.0, 10.0, 2.0, rate_hz=rate_hz))
    assert rep.trimmed_start_s == pytest.approx(3.0, abs=0.55 if rate_hz < 5 else 0.3)
    assert rep.trimmed_end_s == pytest.approx(2.0, abs=0.55 if rate_hz < 5 else 0.3)


def test_trim_walk_without_still_parts_keeps_everything() -> None:
    walk = _still_walk_still(0.0, 10.0, 0.0)
    out, rep = trim_walk(walk)
    assert rep.trimmed_start_s == rep.trimmed_end_s == 0.0
    assert out.n_samples == walk.n_samples


def test_trim_walk_keeps_a_pause_in_the_middle() -> None:
    dt = 0.1
    t = np.arange(0.0, 13.0 + dt / 2, dt)
    x = np.clip(t, 0.0, 5.0) + np.clip(t - 8.0, 0.0, 5.0)  # walk 5 s, stand 3 s, walk 5 s
    walk = Walk(t, np.stack([x, np.zeros_like(x)], axis=1))
    out, rep = trim_walk(walk)
    assert rep.trimmed_start_s == 0.0 and rep.trimmed_end_s == 0.0
    assert out.n_samples == walk.n_samples
    assert smoothed_speed(walk)[int(6.5 / dt)] == pytest.approx(0.0)


def test_trim_walk_fully_still_raises() -> None:
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 10.0, 0.1)
    walk = Walk(t, rng.normal(0.0, 0.01, (t.size, 2)))
    with pytest.raises(InvalidInputError, match="too still to be a walk"):
        trim_walk(walk)


def test_trim_walk_recovers_the_simulators_still_periods() -> None:
    true = _still_walk_still(0.0, 12.0, 0.0, jitter_m=0.0)
    params = OdometryErrorParams(still_start_range_s=(3.0, 3.0), still_end_range_s=(2.0, 2.0))
    measured = apply_odometry_error(true, np.random.default_rng(3), params)
    _, rep = trim_walk(measured)
    assert rep.trimmed_start_s == pytest.approx(3.0, abs=0.4)
    assert rep.trimmed_end_s == pytest.approx(2.0, abs=0.4)


def test_trim_params_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="window_s"):
        TrimParams(window_s=0.0)


# --------------------------------------------------------------------------------------------------
# IMU logs


def _imu_log(still0_s: float, walk_s: float, still1_s: float, rate_hz: float = 50.0, seed: int = 0) -> ImuLog:
    """Still: gravity + noise; walking: a 2 Hz sinusoid of 2 m/s^2 on the vertical."""
    rng = np.random.default_rng(seed)
    t = 1.6e9 + np.arange(0.0, still0_s + walk_s + still1_s, 1.0 / rate_hz)
    rel = t - t[0]
    walking = (rel >= still0_s) & (rel < still0_s + walk_s)
    acc = rng.normal(0.0, 0.05, (t.size, 3))
    acc[:, 2] += G + np.where(walking, 2.0 * np.sin(2 * np.pi * 2.0 * (rel - still0_s)), 0.0)
    gyro = SensorSeries(t, rng.normal(0.0, 0.01, (t.size, 3)))
    mag = SensorSeries(t[::2], np.tile([20.0, 0.0, -40.0], (t[::2].size, 1)))
    rv = SensorSeries(t, np.tile([0.0, 0.0, 0.0, 1.0], (t.size, 1)))
    report = AndroidLogReport(Path("synthetic.txt"), 0, {}, {}, {}, 0, 0)
    return ImuLog(
        accelerometer=SensorSeries(t, acc),
        gyroscope=gyro,
        magnetometer=mag,
        rotation_vector=rv,
        waypoints=Waypoints(t[[0, -1]], np.zeros((2, 2))),
        report=report,
        gyroscope_uncalibrated=SensorSeries(t, np.zeros((t.size, 6))),
    )


def test_activity_variance_known_values() -> None:
    log = _imu_log(0.0, 10.0, 0.0)
    var = activity_variance(log.accelerometer)
    assert np.median(var) == pytest.approx(2.0, rel=0.1)  # A^2 / 2
    still = activity_variance(_imu_log(10.0, 0.0, 0.0).accelerometer)
    assert still.max() < 0.05


def test_trim_imu_known_times() -> None:
    log = _imu_log(3.0, 10.0, 2.0)
    out, rep = trim_imu(log)
    assert rep.trimmed_start_s == pytest.approx(3.0, abs=0.3)
    assert rep.trimmed_end_s == pytest.approx(2.0, abs=0.3)
    assert rep.n_samples_before == log.accelerometer.n_samples
    assert rep.n_samples_after == out.accelerometer.n_samples
    for s in (out.accelerometer, out.gyroscope, out.magnetometer, out.rotation_vector):
        assert s.t_s[0] >= rep.t_start_s and s.t_s[-1] <= rep.t_end_s
    assert out.gyroscope_uncalibrated is not None
    assert out.gyroscope_uncalibrated.n_samples == out.gyroscope.n_samples
    assert out.accelerometer_uncalibrated is None
    assert out.waypoints is log.waypoints
    assert out.report is log.report


def test_trim_imu_still_log_raises() -> None:
    with pytest.raises(InvalidInputError, match="too still to be a walk"):
        trim_imu(_imu_log(8.0, 0.0, 0.0))


def test_trim_imu_real_ilc_log_trims_little() -> None:
    files = sorted(ILC_F1.glob("*.txt.gz")) if ILC_F1.is_dir() else []
    if not files:
        pytest.skip(f"ILC site-1 F1 recordings not found under {ILC_F1}")
    log = read_android_log(files[0])
    out, rep = trim_imu(log)
    duration = log.accelerometer.t_s[-1] - log.accelerometer.t_s[0]
    assert rep.trimmed_s < 0.2 * duration
    assert out.accelerometer.n_samples > 0.8 * log.accelerometer.n_samples


def test_read_recording_trims_only_when_asked(tmp_path: Path) -> None:
    from w2m_core.odometry import read_recording
    from w2m_core.recordings import write_walk_csv

    t = np.arange(0.0, 20.0, 0.1)
    x = np.clip(t - 3.0, 0.0, 14.0)  # still for 3 s, 14 m at 1 m/s, still for 3 s
    path = write_walk_csv(Walk(t, np.c_[x, np.zeros_like(x)]), tmp_path / "w.csv")
    kept = read_recording(path)
    assert kept.trim is None and kept.walk.n_samples == t.size
    cut = read_recording(path, trim=TrimParams())
    assert cut.trim is not None
    assert abs(cut.trim.trimmed_start_s - 3.0) < 0.3 and abs(cut.trim.trimmed_end_s - 3.0) < 0.3
