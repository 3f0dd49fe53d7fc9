"""Pedestrian dead reckoning (PDR) from a phone's IMU: a recording to steps and to a walk.

The pipeline of :func:`pdr_walk`:

1. **Uniform clock.** The accelerometer is resampled on a uniform time grid at its median rate
   (:mod:`w2m_core.odometry._signal`).
2. **Orientation.** The vertical acceleration without gravity and the heading of the phone's top at
   each grid time, from the Android rotation vector or, without one, a tilt-compensated gyroscope
   (:func:`~w2m_core.odometry._orientation.up_acceleration_and_heading`).
3. **Steps** (:func:`~w2m_core.odometry.detect_steps`): peaks of the low-passed vertical
   acceleration with adaptive amplitude, gait-periodicity and bout tests.
4. **Step length** (:func:`~w2m_core.odometry.weinberg_step_length`): ``L = K (a_max - a_min)^(1/4)``
   over a window around each peak, from half-way to the previous peak to half-way to the next
   (``min_step_interval_s`` before the first peak and after the last).
5. **Heading per step**: the circular mean of the phone-top heading since the previous step; the
   phone is assumed held in front of the body, top pointing forward.
6. **Manhattan regularisation** (optional, :func:`~w2m_core.odometry.regularize_headings`): the
   walk's dominant axes are estimated from the length-weighted step headings; headings within
   ``manhattan_threshold_deg`` of one are pulled toward it by ``manhattan_strength``.
7. **Track** (:func:`~w2m_core.odometry.steps_to_track`, or :func:`~w2m_core.odometry.steps_to_walk`
   with ``dense_track=False``): the walk starts at the origin at the first accelerometer time and is
   sampled at ``track_rate_hz``.

Inputs: an :class:`~w2m_core.types.ImuLog` (accelerometer m/s^2, gyroscope rad/s, rotation-vector
quaternions, times in seconds) and :class:`~w2m_core.odometry.PdrParams`; waypoints are never used.
Output: a :class:`~w2m_core.types.Walk` in metres, x east and y north with the rotation vector.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.odometry._heading import dominant_axis_rad, regularize_headings
from w2m_core.odometry._orientation import up_acceleration_and_heading
from w2m_core.odometry._params import PdrParams
from w2m_core.odometry._signal import lowpass, resample_xyz, uniform_time_grid
from w2m_core.odometry._steps import Steps, detect_steps, weinberg_step_length
from w2m_core.odometry._track import steps_to_track, steps_to_walk
from w2m_core.types import ImuLog, Walk

__all__ = ["fixed_stride_walk", "pdr_steps", "pdr_walk"]


def pdr_steps(log: ImuLog, params: PdrParams = PdrParams()) -> Steps:
    """Steps (time, Weinberg length, heading) of a recording, without Manhattan regularisation.

    Parameters
    ----------
    log : the recording; uses the accelerometer and the rotation vector (or the gyroscope).
    params : see :class:`PdrParams`.

    Returns
    -------
    :class:`Steps`.

    Raises
    ------
    InvalidInputError
        Fewer than two accelerometer events, or neither rotation vector nor gyroscope.
    """
    return _steps_and_heading(log, params)[0]


def _steps_and_heading(
    log: ImuLog, params: PdrParams
) -> tuple[Steps, NDArray[np.float64], NDArray[np.float64]]:
    """The steps, and the (n,) uniform time grid (seconds) with the (n,) heading on it (radians)."""
    acc = log.accelerometer
    if acc.n_samples < 2:
        raise InvalidInputError(f"{log.path}: {acc.n_samples} accelerometer event(s); PDR needs a recording")
    t_s, rate_hz = uniform_time_grid(acc)
    acc_dev = resample_xyz(t_s, acc)
    acc_up, heading = up_acceleration_and_heading(log, t_s, acc_dev, rate_hz, params)
    peaks = detect_steps(acc_up, rate_hz, params)
    t0, t1 = float(acc.t_s[0]), float(acc.t_s[-1])
    if peaks.size == 0:
        z = np.zeros(0)
        return Steps(z, z, z, t0, t1), t_s, heading
    f = lowpass(acc_up, rate_hz, params.lowpass_hz, params.lowpass_order)
    mid = (peaks[1:] + peaks[:-1]) // 2
    half = max(1, round(0.5 * params.min_step_interval_s * rate_hz))
    lo = np.r_[max(0, peaks[0] - 2 * half), mid]  # step windows around each peak
    hi = np.r_[mid, min(f.shape[0], peaks[-1] + 2 * half)]
    a_max = np.maximum.reduceat(f, lo)
    a_min = np.minimum.reduceat(f, lo)
    # reduceat reduces lo[i]..lo[i+1]; the last window must stop at hi[-1]
    a_max[-1], a_min[-1] = f[lo[-1] : hi[-1]].max(), f[lo[-1] : hi[-1]].min()
    length = weinberg_step_length(a_max, a_min, params.weinberg_k)
    # heading of step i: circular mean over the time since the previous step
    h_lo = np.r_[max(0, peaks[0] - 2 * half), peaks[:-1]]
    sin_c = np.r_[0.0, np.cumsum(np.sin(heading))]
    cos_c = np.r_[0.0, np.cumsum(np.cos(heading))]
    h_hi = peaks + 1
    step_heading = np.arctan2(sin_c[h_hi] - sin_c[h_lo], cos_c[h_hi] - cos_c[h_lo])
    return Steps(t_s[peaks], length, step_heading, t0, t1), t_s, heading


def pdr_walk(log: ImuLog, params: PdrParams = PdrParams()) -> Walk:
    """Pedestrian dead reckoning: a recording to a walk (Weinberg step length, rotation-vector heading).

    Parameters
    ----------
    log : the recording (waypoints are not used).
    params : see :class:`PdrParams`; ``manhattan=False`` keeps the raw headings.

    Returns
    -------
    :class:`~w2m_core.types.Walk` with ``t_s`` on the recording's clock (Unix seconds) and ``xy_m`` in
    metres, x east and y north with the rotation vector (an arbitrary rotation with the gyroscope
    fallback), starting at the origin.
    """
    steps, t_s, heading = _steps_and_heading(log, params)
    if not params.dense_track:
        step_heading = steps.heading_rad
        if params.manhattan and steps.n_steps:
            step_heading = regularize_headings(
                step_heading,
                threshold_deg=params.manhattan_threshold_deg,
                strength=params.manhattan_strength,
                weight=steps.length_m,
            )
        return steps_to_walk(steps, step_heading)
    if params.manhattan and steps.n_steps:
        # the axes come from the steps (their length-weighted headings), as without the dense track
        axis = dominant_axis_rad(steps.heading_rad, steps.length_m)
        heading = regularize_headings(
            heading, axis, threshold_deg=params.manhattan_threshold_deg, strength=params.manhattan_strength
        )
    return _track(steps, t_s, heading, params)


def _track(steps: Steps, t_s: NDArray[np.float64], heading: NDArray[np.float64], params: PdrParams) -> Walk:
    if t_s.shape[0] < 2:
        return steps_to_walk(steps)
    return steps_to_track(steps, t_s, heading, params.max_step_interval_s, params.track_rate_hz)


def fixed_stride_walk(log: ImuLog, stride_m: float = 0.7, params: PdrParams = PdrParams()) -> Walk:
    """The fixed-stride baseline: the same steps and raw headings, every step ``stride_m`` long.

    Parameters
    ----------
    log : the recording.
    stride_m : the length of every step, metres.
    params : step detection and orientation parameters (Manhattan regularisation is not applied).

    Returns
    -------
    :class:`~w2m_core.types.Walk`, as :func:`pdr_walk`.
    """
    if not stride_m > 0:
        raise InvalidInputError(f"stride_m={stride_m}; it must be positive")
    steps, t_s, heading = _steps_and_heading(log, params)
    fixed = Steps(
        steps.t_s, np.full(steps.n_steps, float(stride_m)), steps.heading_rad, steps.t_start_s, steps.t_end_s
    )
    if not params.dense_track:
        return steps_to_walk(fixed)
    return _track(fixed, t_s, heading, params)
