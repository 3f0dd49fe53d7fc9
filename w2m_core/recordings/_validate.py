"""Sanity checks of recordings before odometry: gaps, rate changes, ranges, units, length, activity.

:func:`validate_imu` checks an :class:`~w2m_core.recordings.ImuLog`, :func:`validate_walk` a
:class:`~w2m_core.types.Walk`. Problems that make the recording unusable raise
:class:`~w2m_core.errors.InvalidInputError`; the others are recorded as warnings in the returned
:class:`ValidationReport` (never printed, never logged: the caller decides).

Checks and thresholds (:class:`ValidationParams`)
-------------------------------------------------
gap (warning)
    consecutive events of one series more than ``max(gap_s, gap_factor * median dt)`` apart
    (0.5 s, 3 x the median interval, so that a walk sampled once per step is not all gaps).
rate change (warning)
    the median rate of the first and of the last third of a series differ by more than
    ``rate_change_frac`` (30 %), measured as ``max / min - 1``; needs ``min_samples_rate`` events.
out of range (warning)
    accelerometer magnitude above ``max_accel_g`` (20 g = 196 m/s^2), gyroscope magnitude above
    ``max_gyro_rad_s`` (35 rad/s, the full scale of common MEMS gyroscopes), or non-finite values.
accelerometer in g (error)
    median accelerometer magnitude within ``g_units_range`` (0.5 .. 2): the log is in g, not
    m/s^2. A median outside ``gravity_range_mps2`` (8 .. 11.6 m/s^2) otherwise is a warning
    (gravity removed, or a badly calibrated sensor).
too short (error)
    an IMU log whose accelerometer spans less than ``min_duration_s`` (3 s); a walk shorter than
    ``min_duration_s`` or with a path shorter than ``min_length_m`` (2 m).
too still (error)
    no accelerometer event whose step activity (:func:`~w2m_core.recordings._trim.activity_variance`
    over ``TrimParams.activity_window_s``) exceeds ``TrimParams.activity_threshold_mps2_sq``.
implausible speed (warning, walks)
    a displacement between consecutive samples faster than ``max_speed_mps`` (3 m/s).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError, RecordingError
from w2m_core.recordings._trim import TrimParams, activity_variance
from w2m_core.types import ImuLog, SensorSeries, Walk

__all__ = ["ValidationParams", "ValidationReport", "validate_imu", "validate_walk"]

G_MPS2 = 9.80665


@dataclass(frozen=True, slots=True)
class ValidationParams:
    """Thresholds of :func:`validate_imu` and :func:`validate_walk` (see the module docstring).

    Attributes
    ----------
    gap_s : a jump in time longer than this (and than ``gap_factor`` median intervals) is a gap, s.
    gap_factor : see ``gap_s``.
    rate_change_frac : allowed relative difference of the first- and last-third median rates.
    min_samples_rate : series with fewer events are not checked for rate changes.
    max_accel_g : accelerometer magnitude range, in g.
    max_gyro_rad_s : gyroscope magnitude range, rad/s.
    g_units_range : median accelerometer magnitudes in this range mean the log is in g.
    gravity_range_mps2 : plausible median accelerometer magnitude, m/s^2.
    min_duration_s : shortest recording, seconds.
    min_length_m : shortest walk path, metres.
    max_speed_mps : fastest plausible speed between two walk samples, m/s.
    trim : the activity window and threshold of the "too still" check.
    """

    gap_s: float = 0.5
    gap_factor: float = 3.0
    rate_change_frac: float = 0.3
    min_samples_rate: int = 30
    max_accel_g: float = 20.0
    max_gyro_rad_s: float = 35.0
    g_units_range: tuple[float, float] = (0.5, 2.0)
    gravity_range_mps2: tuple[float, float] = (8.0, 11.6)
    min_duration_s: float = 3.0
    min_length_m: float = 2.0
    max_speed_mps: float = 3.0
    trim: TrimParams = field(default_factory=TrimParams)


@dataclass(frozen=True, slots=True)
class ValidationReport:
    """What a validation found (only problems that do not make the recording unusable).

    Attributes
    ----------
    warnings : one human-readable line per problem found.
    rate_hz : median event rate per series name (``"accelerometer"`` ..., ``"walk"``), Hz.
    n_gaps : gaps over all series.
    max_gap_s : the longest gap over all series, seconds (0.0 without gaps).
    duration_s : duration of the recording (accelerometer span for an IMU log), seconds.
    """

    warnings: tuple[str, ...]
    rate_hz: Mapping[str, float]
    n_gaps: int
    max_gap_s: float
    duration_s: float

    @property
    def ok(self) -> bool:
        """Whether no warning was raised."""
        return not self.warnings


# --------------------------------------------------------------------------------------------------
# per-series checks


def _gaps(t_s: NDArray[np.float64], name: str, p: ValidationParams, warnings: list[str]) -> tuple[int, float]:
    """Count the gaps of one series; append a warning when there are some."""
    if t_s.size < 2:
        return 0, 0.0
    dt = np.diff(t_s)
    pos = dt[dt > 0]
    med = float(np.median(pos)) if pos.size else 0.0
    limit = max(p.gap_s, p.gap_factor * med)
    gap = dt > limit
    n = int(np.count_nonzero(gap))
    if n == 0:
        return 0, 0.0
    k = int(np.argmax(dt))
    longest = float(dt[k])
    warnings.append(
        f"{name}: {n} gap(s) longer than {limit:.3g} s, the longest {longest:.2f} s at "
        f"t = {float(t_s[k] - t_s[0]):.2f} s from its start"
    )
    return n, longest


def _median_rate(t_s: NDArray[np.float64]) -> float:
    dt = np.diff(t_s)
    dt = dt[dt > 0]
    return float(1.0 / np.median(dt)) if dt.size else 0.0


def _rate_change(t_s: NDArray[np.float64], name: str, p: ValidationParams, warnings: list[str]) -> None:
    n = t_s.size
    if n < max(p.min_samples_rate, 6):
        return
    third = n // 3
    r_first, r_last = _median_rate(t_s[: third + 1]), _median_rate(t_s[n - third - 1 :])
    if r_first <= 0 or r_last <= 0:
        return
    change = max(r_first, r_last) / min(r_first, r_last) - 1.0
    if change > p.rate_change_frac:
        warnings.append(
            f"{name}: the sampling rate changes from {r_first:.3g} Hz (first third) to {r_last:.3g} Hz "
            f"(last third), {100 * change:.0f} % > {100 * p.rate_change_frac:.0f} %"
        )


def _series(log: ImuLog) -> dict[str, SensorSeries]:
    out = {
        "accelerometer": log.accelerometer,
        "gyroscope": log.gyroscope,
        "magnetometer": log.magnetometer,
        "rotation_vector": log.rotation_vector,
    }
    for name in ("accelerometer_uncalibrated", "gyroscope_uncalibrated", "magnetometer_uncalibrated"):
        s = getattr(log, name)
        if s is not None:
            out[name] = s
    return out


# --------------------------------------------------------------------------------------------------
# public API


def validate_imu(log: ImuLog, params: ValidationParams = ValidationParams()) -> ValidationReport:
    """Check an IMU log: gaps, rate changes, ranges, units, duration and activity.

    Parameters
    ----------
    log : the IMU log.
    params : thresholds (see the module docstring).

    Returns
    -------
    The warnings and per-series statistics.

    Raises
    ------
    RecordingError
        (an :class:`InvalidInputError`) when the accelerometer is in g instead of m/s^2.
    InvalidInputError
        When the log has no accelerometer, is shorter than ``params.min_duration_s``, or is too
        still to be a walk.
    """
    p = params
    acc = log.accelerometer
    where = str(log.path)
    if acc.n_samples < 2:
        raise InvalidInputError(f"{where}: {acc.n_samples} accelerometer events; a walk log needs them")
    duration = float(acc.t_s[-1] - acc.t_s[0])
    if duration < p.min_duration_s:
        raise InvalidInputError(
            f"{where}: the accelerometer spans {duration:.2f} s, too short to be a walk "
            f"(at least {p.min_duration_s:g} s)"
        )
    acc_xyz = acc.values[:, :3]
    finite = np.all(np.isfinite(acc_xyz), axis=1)
    mag = np.linalg.norm(acc_xyz[finite], axis=1)
    med = float(np.median(mag)) if mag.size else float("nan")
    lo_g, hi_g = p.g_units_range
    if lo_g <= med <= hi_g:
        raise RecordingError(
            f"{where}: the median accelerometer magnitude is {med:.3f}: the accelerometer is in g, "
            f"not m/s^2; multiply by {G_MPS2:.2f}"
        )

    warnings: list[str] = []
    lo_m, hi_m = p.gravity_range_mps2
    if not lo_m <= med <= hi_m:
        warnings.append(
            f"accelerometer: median magnitude {med:.2f} m/s^2, expected gravity ({G_MPS2:.2f}); "
            "gravity removed or a badly calibrated sensor?"
        )
    rate_hz: dict[str, float] = {}
    n_gaps, max_gap = 0, 0.0
    for name, s in _series(log).items():
        rate_hz[name] = s.rate_hz
        if s.n_samples == 0:
            if name in ("accelerometer", "gyroscope"):
                warnings.append(f"{name}: no events")
            continue
        n, longest = _gaps(s.t_s, name, p, warnings)
        n_gaps += n
        max_gap = max(max_gap, longest)
        _rate_change(s.t_s, name, p, warnings)
        bad = int(np.count_nonzero(~np.all(np.isfinite(s.values), axis=1)))
        if bad:
            warnings.append(f"{name}: {bad} event(s) with NaN or inf values")

    rv = log.rotation_vector.values
    if rv.shape[0]:  # unit quaternions unless the values were far out of range (|x, y, z| overflowing)
        n_not_unit = int(np.count_nonzero(~(np.abs(np.linalg.norm(rv, axis=1) - 1.0) <= 1e-6)))
        if n_not_unit:
            warnings.append(
                f"rotation_vector: {n_not_unit} event(s) are not rotations (values far outside [-1, 1]); "
                "a broken orientation sensor? Dead-reckon it from the gyroscope instead "
                "(PdrParams(use_rotation_vector=False))"
            )
    n_over = int(np.count_nonzero(mag > p.max_accel_g * G_MPS2))
    if n_over:
        warnings.append(
            f"accelerometer: {n_over} event(s) with magnitude above {p.max_accel_g:g} g "
            f"(max {float(mag.max()):.1f} m/s^2); a knock or a broken sensor?"
        )
    gyro = log.gyroscope.values[:, :3]
    if gyro.shape[0]:
        g_mag = np.linalg.norm(gyro[np.all(np.isfinite(gyro), axis=1)], axis=1)
        n_fast = int(np.count_nonzero(g_mag > p.max_gyro_rad_s))
        if n_fast:
            warnings.append(
                f"gyroscope: {n_fast} event(s) with magnitude above {p.max_gyro_rad_s:g} rad/s "
                f"(max {float(g_mag.max()):.1f}); degrees per second instead of rad/s?"
            )

    var = activity_variance(SensorSeries(acc.t_s[finite], acc_xyz[finite]), p.trim.activity_window_s)
    if var.size == 0 or float(var.max()) <= p.trim.activity_threshold_mps2_sq:
        peak = float(var.max()) if var.size else 0.0
        raise InvalidInputError(
            f"{where}: the log is too still to be a walk: the variance of the accelerometer magnitude over "
            f"{p.trim.activity_window_s:g} s never exceeds {p.trim.activity_threshold_mps2_sq:g} (m/s^2)^2 "
            f"(peak {peak:.3g}); check that the phone was carried while walking"
        )
    return ValidationReport(
        warnings=tuple(warnings),
        rate_hz=MappingProxyType(rate_hz),
        n_gaps=n_gaps,
        max_gap_s=max_gap,
        duration_s=duration,
    )


def validate_walk(walk: Walk, params: ValidationParams = ValidationParams()) -> ValidationReport:
    """Check a trajectory: gaps, rate changes, implausible speeds, duration and length.

    Parameters
    ----------
    walk : the walk.
    params : thresholds (see the module docstring).

    Returns
    -------
    The warnings and statistics (``rate_hz`` has the single key ``"walk"``).

    Raises
    ------
    InvalidInputError
        When the walk lasts less than ``params.min_duration_s`` or its path is shorter than
        ``params.min_length_m``.
    """
    p = params
    if walk.duration_s < p.min_duration_s:
        raise InvalidInputError(
            f"the walk lasts {walk.duration_s:.2f} s, too short to be a walk (at least {p.min_duration_s:g} s)"
        )
    if walk.length_m < p.min_length_m:
        raise InvalidInputError(
            f"the walk's path is {walk.length_m:.2f} m long, too short to be a walk "
            f"(at least {p.min_length_m:g} m)"
        )
    warnings: list[str] = []
    n_gaps, max_gap = _gaps(walk.t_s, "walk", p, warnings)
    _rate_change(walk.t_s, "walk", p, warnings)
    with np.errstate(over="ignore"):  # a sample at 1e308 m: an infinite speed, said below
        speed = np.linalg.norm(np.diff(walk.xy_m, axis=0), axis=1) / np.diff(walk.t_s)
    fast = speed > p.max_speed_mps
    n_fast = int(np.count_nonzero(fast))
    if n_fast:
        k = int(np.argmax(speed))
        warnings.append(
            f"walk: {n_fast} step(s) faster than {p.max_speed_mps:g} m/s, the fastest {float(speed[k]):.2f} m/s "
            f"at t = {float(walk.t_s[k] - walk.t_s[0]):.2f} s; a position jump?"
        )
    return ValidationReport(
        warnings=tuple(warnings),
        rate_hz=MappingProxyType({"walk": _median_rate(walk.t_s)}),
        n_gaps=n_gaps,
        max_gap_s=max_gap,
        duration_s=walk.duration_s,
    )
