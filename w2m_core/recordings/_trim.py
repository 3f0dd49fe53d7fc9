"""Start/stop trimming: cut the standing-still head and tail of a walk or of an IMU log.

People stand still, fiddle with the phone or pocket it before and after walking. These parts carry no
room evidence (and, in inertial odometry, only drift), so they are cut. Only the head and the tail
are cut: pauses inside the walk stay.

Trajectories (:func:`trim_walk`)
    The speed of a walk is smoothed as the net displacement over a centred window of
    ``TrimParams.window_s`` (1 s) divided by the window's span, with positions linearly interpolated
    at ``t - w/2`` and ``t + w/2`` (clipped to the walk). Net displacement, unlike path length, is
    insensitive to hand jitter (1 cm of jitter gives a few cm/s). A sample is *moving* when this speed
    exceeds ``TrimParams.speed_threshold_mps`` (0.25 m/s, a quarter of a slow indoor walking speed).

IMU logs (:func:`trim_imu`)
    The step activity is the variance of the accelerometer magnitude ``|a|`` over a centred window of
    ``TrimParams.activity_window_s`` (1 s, about two steps). Walking with the phone in the hand gives
    variances of 1 to 10 (m/s^2)^2; a phone held still, a few 1e-3 (m/s^2)^2. A sample is *active*
    when the variance exceeds ``TrimParams.activity_threshold_mps2_sq`` (0.5 (m/s^2)^2; a vertical
    bounce of amplitude ``A`` gives a variance ``A^2 / 2``, so 0.5 is a bounce of 1 m/s^2).

Boundary refinement
    A centred window blurs an onset over ``w``: the smoothed signal ramps from the still level at
    ``t_on - w/2`` to the walking level at ``t_on + w/2``, so a fixed threshold well below the walking
    level fires up to ``w/2`` early. The first (last) moving sample is therefore moved inward, by at
    most ``w/2``, to the first (last) sample where the signal reaches half of its median over the
    moving samples (the middle of the ramp is the onset), when that is above the threshold.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types import ImuLog, SensorSeries, Walk

__all__ = [
    "TrimParams",
    "TrimReport",
    "activity_variance",
    "smoothed_speed",
    "trim_imu",
    "trim_walk",
]


@dataclass(frozen=True, slots=True)
class TrimParams:
    """Parameters of :func:`trim_walk` and :func:`trim_imu`.

    Attributes
    ----------
    window_s : width of the centred window over which the walk's speed is smoothed, seconds.
    speed_threshold_mps : a walk sample moves when its smoothed speed exceeds this, m/s.
    activity_window_s : width of the centred window of the accelerometer-magnitude variance, seconds.
    activity_threshold_mps2_sq : an IMU sample is active when that variance exceeds this, (m/s^2)^2.
    refine : move the detected boundaries inward to the middle of the onset ramp (module docstring).
    """

    window_s: float = 1.0
    speed_threshold_mps: float = 0.25
    activity_window_s: float = 1.0
    activity_threshold_mps2_sq: float = 0.5
    refine: bool = True

    def __post_init__(self) -> None:
        for name in ("window_s", "speed_threshold_mps", "activity_window_s", "activity_threshold_mps2_sq"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise InvalidInputError(f"{name}={v}; it must be finite and positive")


@dataclass(frozen=True, slots=True)
class TrimReport:
    """What a trim cut.

    Attributes
    ----------
    trimmed_start_s : time cut at the start, seconds.
    trimmed_end_s : time cut at the end, seconds.
    n_samples_before : samples before trimming (accelerometer events for an IMU log).
    n_samples_after : samples kept.
    t_start_s, t_end_s : the kept interval, seconds (the input's clock).
    """

    trimmed_start_s: float
    trimmed_end_s: float
    n_samples_before: int
    n_samples_after: int
    t_start_s: float
    t_end_s: float

    @property
    def trimmed_s(self) -> float:
        """Time cut at both ends, seconds."""
        return self.trimmed_start_s + self.trimmed_end_s


# --------------------------------------------------------------------------------------------------
# signals


def _window_bounds(t_s: NDArray[np.float64], window_s: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Index ranges ``[lo, hi)`` of the samples within ``window_s / 2`` of each sample."""
    half = 0.5 * window_s
    lo = np.searchsorted(t_s, t_s - half, side="left").astype(np.int64)
    hi = np.searchsorted(t_s, t_s + half, side="right").astype(np.int64)
    return lo, hi


def smoothed_speed(walk: Walk, window_s: float = 1.0) -> NDArray[np.float64]:
    """Speed of a walk smoothed over a centred window.

    Parameters
    ----------
    walk : the walk.
    window_s : window width, seconds.

    Returns
    -------
    (n,) float64, m/s: ``|xy(t + w/2) - xy(t - w/2)| / span`` with positions interpolated linearly,
    the window clipped to the walk and ``span`` the clipped window's duration.
    """
    t, xy = walk.t_s, walk.xy_m
    half = 0.5 * window_s
    t_lo = np.maximum(t - half, t[0])
    t_hi = np.minimum(t + half, t[-1])
    dx = np.interp(t_hi, t, xy[:, 0]) - np.interp(t_lo, t, xy[:, 0])
    dy = np.interp(t_hi, t, xy[:, 1]) - np.interp(t_lo, t, xy[:, 1])
    span = np.maximum(t_hi - t_lo, 1e-9)
    return np.asarray(np.hypot(dx, dy) / span, dtype=np.float64)


def activity_variance(accelerometer: SensorSeries, window_s: float = 1.0) -> NDArray[np.float64]:
    """Step activity: the variance of the accelerometer magnitude over a centred window.

    Parameters
    ----------
    accelerometer : accelerometer events, values (n, >=3) m/s^2 (the first three columns are used).
    window_s : window width, seconds (time-based, so irregular sampling is fine).

    Returns
    -------
    (n,) float64, (m/s^2)^2; zeros where the window holds a single event.
    """
    t = accelerometer.t_s
    if t.size == 0:
        return np.zeros(0)
    mag = np.linalg.norm(accelerometer.values[:, :3], axis=1)
    mag = mag - float(np.median(mag))  # centred, for a numerically stable E[x^2] - E[x]^2
    lo, hi = _window_bounds(t, window_s)
    c1 = np.concatenate([[0.0], np.cumsum(mag)])
    c2 = np.concatenate([[0.0], np.cumsum(mag * mag)])
    n = (hi - lo).astype(np.float64)
    mean = (c1[hi] - c1[lo]) / n
    var = (c2[hi] - c2[lo]) / n - mean * mean
    return np.asarray(np.maximum(var, 0.0), dtype=np.float64)


def _active_span(
    t_s: NDArray[np.float64], level: NDArray[np.float64], threshold: float, window_s: float, refine: bool
) -> tuple[int, int] | None:
    """First and last index (inclusive) of the active part of a signal, or None when none is active."""
    active = level > threshold
    if not active.any():
        return None
    idx = np.flatnonzero(active)
    i0, i1 = int(idx[0]), int(idx[-1])
    if refine:
        half_level = 0.5 * float(np.median(level[active]))
        if half_level > threshold:
            half = 0.5 * window_s
            head = np.flatnonzero((level >= half_level) & (t_s <= t_s[i0] + half) & (t_s >= t_s[i0]))
            tail = np.flatnonzero((level >= half_level) & (t_s >= t_s[i1] - half) & (t_s <= t_s[i1]))
            j0 = int(head[0]) if head.size else i0
            j1 = int(tail[-1]) if tail.size else i1
            if j0 < j1:
                i0, i1 = j0, j1
    return i0, i1


# --------------------------------------------------------------------------------------------------
# public API


def trim_walk(walk: Walk, params: TrimParams = TrimParams()) -> tuple[Walk, TrimReport]:
    """Cut the standing-still head and tail of a walk (pauses inside it stay).

    Parameters
    ----------
    walk : the walk, (n,) times and (n, 2) positions.
    params : window and speed threshold (see the module docstring).

    Returns
    -------
    The walk from its first to its last moving sample, and what was cut.

    Raises
    ------
    InvalidInputError
        When no sample (or a single one) moves faster than ``params.speed_threshold_mps``.
    """
    speed = smoothed_speed(walk, params.window_s)
    span = _active_span(walk.t_s, speed, params.speed_threshold_mps, params.window_s, params.refine)
    if span is None or span[1] <= span[0]:
        raise InvalidInputError(
            f"the walk is too still to be a walk: its speed smoothed over {params.window_s:g} s never "
            f"exceeds {params.speed_threshold_mps:g} m/s (peak {float(speed.max()):.3f} m/s); check the "
            "recording or lower TrimParams.speed_threshold_mps"
        )
    i0, i1 = span
    out = Walk(walk.t_s[i0 : i1 + 1], walk.xy_m[i0 : i1 + 1])
    report = TrimReport(
        trimmed_start_s=float(walk.t_s[i0] - walk.t_s[0]),
        trimmed_end_s=float(walk.t_s[-1] - walk.t_s[i1]),
        n_samples_before=walk.n_samples,
        n_samples_after=out.n_samples,
        t_start_s=float(walk.t_s[i0]),
        t_end_s=float(walk.t_s[i1]),
    )
    return out, report


def _cut(series: SensorSeries, t0_s: float, t1_s: float) -> SensorSeries:
    keep = (series.t_s >= t0_s) & (series.t_s <= t1_s)
    return SensorSeries(series.t_s[keep], series.values[keep])


def trim_imu(log: ImuLog, params: TrimParams = TrimParams()) -> tuple[ImuLog, TrimReport]:
    """Cut the inactive head and tail of an IMU log, from the accelerometer's step activity.

    Every sensor series (the uncalibrated ones included) is cut to the active interval of the
    accelerometer; waypoints, header and report are kept as they are.

    Parameters
    ----------
    log : the IMU log.
    params : window and activity threshold (see the module docstring).

    Returns
    -------
    The cut log, and what was cut (sample counts are accelerometer events; times relative to the
    first and last accelerometer events).

    Raises
    ------
    InvalidInputError
        When the log has no accelerometer events, or none is active.
    """
    acc = log.accelerometer
    if acc.n_samples < 2:
        raise InvalidInputError(
            f"{log.path}: {acc.n_samples} accelerometer events; trimming needs the accelerometer"
        )
    var = activity_variance(acc, params.activity_window_s)
    span = _active_span(
        acc.t_s, var, params.activity_threshold_mps2_sq, params.activity_window_s, params.refine
    )
    if span is None or span[1] <= span[0]:
        raise InvalidInputError(
            f"{log.path}: the log is too still to be a walk: the variance of the accelerometer magnitude "
            f"over {params.activity_window_s:g} s never exceeds {params.activity_threshold_mps2_sq:g} "
            f"(m/s^2)^2 (peak {float(var.max()):.3g}); check that the phone was carried while walking"
        )
    t0, t1 = float(acc.t_s[span[0]]), float(acc.t_s[span[1]])

    def cut_opt(s: SensorSeries | None) -> SensorSeries | None:
        return None if s is None else _cut(s, t0, t1)

    out = dataclasses.replace(
        log,
        accelerometer=_cut(acc, t0, t1),
        gyroscope=_cut(log.gyroscope, t0, t1),
        magnetometer=_cut(log.magnetometer, t0, t1),
        rotation_vector=_cut(log.rotation_vector, t0, t1),
        accelerometer_uncalibrated=cut_opt(log.accelerometer_uncalibrated),
        gyroscope_uncalibrated=cut_opt(log.gyroscope_uncalibrated),
        magnetometer_uncalibrated=cut_opt(log.magnetometer_uncalibrated),
    )
    report = TrimReport(
        trimmed_start_s=t0 - float(acc.t_s[0]),
        trimmed_end_s=float(acc.t_s[-1]) - t1,
        n_samples_before=acc.n_samples,
        n_samples_after=out.accelerometer.n_samples,
        t_start_s=t0,
        t_end_s=t1,
    )
    return out, report
