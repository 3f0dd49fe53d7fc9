"""Validation of IMU logs and walks: one hand-made log or walk per problem."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from w2m_core.errors import InvalidInputError, RecordingError
from w2m_core.recordings import ValidationParams, read_android_log, validate_imu, validate_walk
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Walk, Waypoints

G = 9.80665


def _times(duration_s: float, rate_hz: float) -> np.ndarray:
    return 1.6e9 + np.arange(0.0, duration_s, 1.0 / rate_hz)


def _acc(t: np.ndarray, seed: int = 0, walking: bool = True) -> np.ndarray:
    """Gravity + noise, plus a 2 Hz vertical bounce of 2 m/s^2 when walking."""
    rng = np.random.default_rng(seed)
    acc = rng.normal(0.0, 0.05, (t.size, 3))
    acc[:, 2] += G + (2.0 * np.sin(2 * np.pi * 2.0 * (t - t[0])) if walking else 0.0)
    return acc


def _log(
    acc_t: np.ndarray | None = None,
    acc: np.ndarray | None = None,
    gyro: np.ndarray | None = None,
    duration_s: float = 10.0,
) -> ImuLog:
    if acc_t is None:
        acc_t = _times(duration_s, 50.0)
    if acc is None:
        acc = _acc(acc_t)
    t = _times(float(acc_t[-1] - 1.6e9) + 1e-6, 50.0)
    gyro_v = np.zeros((t.size, 3)) if gyro is None else gyro
    return ImuLog(
        accelerometer=SensorSeries(acc_t, acc),
        gyroscope=SensorSeries(t, gyro_v),
        magnetometer=SensorSeries(t, np.tile([20.0, 0.0, -40.0], (t.size, 1))),
        rotation_vector=SensorSeries(t, np.tile([0.0, 0.0, 0.0, 1.0], (t.size, 1))),
        waypoints=Waypoints(np.zeros(0), np.zeros((0, 2))),
        report=AndroidLogReport(Path("synthetic.txt"), 0, {}, {}, {}, 0, 0),
    )


def test_clean_log_has_no_warnings() -> None:
    rep = validate_imu(_log())
    assert rep.warnings == ()
    assert rep.ok
    assert rep.rate_hz["accelerometer"] == pytest.approx(50.0)
    assert rep.rate_hz["gyroscope"] == pytest.approx(50.0)
    assert rep.n_gaps == 0 and rep.max_gap_s == 0.0
    assert rep.duration_s == pytest.approx(10.0, abs=0.05)


def test_gap_is_a_warning() -> None:
    t = _times(10.0, 50.0)
    keep = (t - t[0] < 4.0) | (t - t[0] > 5.0)
    rep = validate_imu(_log(t[keep], _acc(t)[keep]))
    assert rep.n_gaps == 1
    assert rep.max_gap_s == pytest.approx(1.02, abs=0.02)
    assert any("accelerometer" in w and "gap" in w for w in rep.warnings)


def test_rate_change_is_a_warning() -> None:
    t = np.concatenate([_times(5.0, 50.0), _times(5.0, 25.0) + 5.0])
    rep = validate_imu(_log(t, _acc(t)))
    assert any("sampling rate changes" in w for w in rep.warnings)
    assert rep.n_gaps == 0


def test_small_rate_jitter_is_not_a_warning() -> None:
    t = np.concatenate([_times(5.0, 50.0), _times(5.0, 45.0) + 5.0])
    assert not any("sampling rate" in w for w in validate_imu(_log(t, _acc(t))).warnings)


def test_accelerometer_out_of_range_is_a_warning() -> None:
    t = _times(10.0, 50.0)
    acc = _acc(t)
    acc[100] = [0.0, 0.0, 250.0]
    rep = validate_imu(_log(t, acc))
    assert any("above 20 g" in w for w in rep.warnings)


def test_gyroscope_out_of_range_is_a_warning() -> None:
    t = _times(10.0, 50.0)
    gyro = np.zeros((t.size, 3))
    gyro[10:20, 2] = 40.0
    rep = validate_imu(_log(gyro=gyro))
    assert any("gyroscope" in w and "35 rad/s" in w for w in rep.warnings)


def test_nan_values_are_a_warning() -> None:
    t = _times(10.0, 50.0)
    acc = _acc(t)
    acc[7, 0] = np.nan
    rep = validate_imu(_log(t, acc))
    assert any("NaN" in w for w in rep.warnings)


def test_rotation_vector_out_of_range_is_a_warning(tmp_path: Path) -> None:
    # what the reader makes of a rotation vector far outside [-1, 1]: not a rotation
    p = tmp_path / "rv.txt"
    p.write_text("1000\tTYPE_ACCELEROMETER\t0\t0\t9.8\n1000\tTYPE_ROTATION_VECTOR\t1e200\t0\t0\t3\n")
    q = read_android_log(p).rotation_vector.values[0]
    assert q.tolist() == [0.0, 0.0, 0.0, 0.0]
    base = _log()
    rv = np.array(base.rotation_vector.values)
    rv[[5, 9]] = q
    log = dataclasses.replace(base, rotation_vector=SensorSeries(base.rotation_vector.t_s, rv))
    rep = validate_imu(log)
    assert any("rotation_vector: 2 event(s) are not rotations" in w for w in rep.warnings), rep.warnings
    assert validate_imu(base).warnings == ()


def test_accelerometer_in_g_raises() -> None:
    t = _times(10.0, 50.0)
    with pytest.raises(InvalidInputError, match=r"in g, not m/s\^2; multiply by 9.81") as info:
        validate_imu(_log(t, _acc(t) / G))
    assert isinstance(info.value, RecordingError)


def test_gravity_removed_is_a_warning() -> None:
    t = _times(10.0, 50.0)
    acc = _acc(t)
    acc[:, 2] -= G - 4.0  # median magnitude ~4 m/s^2
    rep = validate_imu(_log(t, acc))
    assert any("median magnitude" in w for w in rep.warnings)


def test_short_log_raises() -> None:
    with pytest.raises(InvalidInputError, match="too short"):
        validate_imu(_log(duration_s=2.0))


def test_still_log_raises() -> None:
    t = _times(10.0, 50.0)
    with pytest.raises(InvalidInputError, match="too still to be a walk"):
        validate_imu(_log(t, _acc(t, walking=False)))


def test_log_without_accelerometer_raises() -> None:
    log = _log()
    empty = ImuLog(
        accelerometer=SensorSeries.empty(3),
        gyroscope=log.gyroscope,
        magnetometer=log.magnetometer,
        rotation_vector=log.rotation_vector,
        waypoints=log.waypoints,
        report=log.report,
    )
    with pytest.raises(InvalidInputError, match="accelerometer"):
        validate_imu(empty)


# --------------------------------------------------------------------------------------------------
# walks


def _walk(duration_s: float = 10.0, rate_hz: float = 10.0, speed_mps: float = 1.0) -> Walk:
    t = np.arange(0.0, duration_s + 0.5 / rate_hz, 1.0 / rate_hz)
    return Walk(t, np.stack([speed_mps * t, np.zeros_like(t)], axis=1))


def test_clean_walk_has_no_warnings() -> None:
    rep = validate_walk(_walk())
    assert rep.warnings == ()
    assert rep.rate_hz == {"walk": pytest.approx(10.0)}
    assert rep.duration_s == pytest.approx(10.0)


def test_walk_sampled_once_per_step_has_no_gaps() -> None:
    assert validate_walk(_walk(rate_hz=1.6)).n_gaps == 0


def test_walk_gap_is_a_warning() -> None:
    w = _walk()
    keep = (w.t_s < 3.95) | (w.t_s > 5.55)
    rep = validate_walk(Walk(w.t_s[keep], w.xy_m[keep]))
    assert rep.n_gaps == 1
    assert rep.max_gap_s == pytest.approx(1.7, abs=0.01)
    assert any("gap" in w for w in rep.warnings)


def test_walk_rate_change_is_a_warning() -> None:
    t = np.concatenate([np.arange(0.0, 5.0, 0.1), np.arange(5.0, 10.0, 0.2)])
    rep = validate_walk(Walk(t, np.stack([t, np.zeros_like(t)], axis=1)))
    assert any("sampling rate changes" in w for w in rep.warnings)


def test_walk_speed_jump_is_a_warning() -> None:
    w = _walk()
    xy = np.array(w.xy_m)
    xy[50:, 1] += 2.0  # a 2 m jump in 0.1 s
    rep = validate_walk(Walk(w.t_s, xy))
    assert any("faster than 3 m/s" in w for w in rep.warnings)


def test_walk_too_short_in_time_raises() -> None:
    with pytest.raises(InvalidInputError, match="too short"):
        validate_walk(_walk(duration_s=2.0))


def test_walk_too_short_in_length_raises() -> None:
    with pytest.raises(InvalidInputError, match=r"1\.00 m long, too short"):
        validate_walk(_walk(duration_s=10.0, speed_mps=0.1))


def test_thresholds_are_parameters() -> None:
    rep = validate_walk(_walk(speed_mps=1.0), ValidationParams(max_speed_mps=0.5))
    assert any("faster than 0.5 m/s" in w for w in rep.warnings)
