"""Simulated phone IMU recordings of a walk, and a writer of Android sensor logs.

:func:`simulate_imu` turns a :class:`~w2m_core.types.Walk` into the :class:`~w2m_core.recordings.ImuLog`
a phone held in front of the walker would have recorded; :func:`write_android_log` writes any
:class:`~w2m_core.recordings.ImuLog` in the Indoor Location Competition text layout that
:func:`~w2m_core.recordings.read_android_log` reads. Together with :func:`w2m_core.odometry.pdr_walk`
they close the loop *walk -> IMU log -> pedestrian dead reckoning -> walk*; :func:`rigid_align_to_truth`
scores the result.

The model
---------
*Frames.* The walk frame (metres) is turned by an angle ``rho`` (``walk_frame_rotation_range_rad``) into
the Android world frame (x east, y north, z up). The device frame is the phone's (x right, y top, z out
of the screen). Times ``tau`` count seconds from the start of walking; the log stands still for
``T0`` seconds before (``still_start_range_s``) and ``T1`` seconds after (``still_end_range_s``).

*Body.* The walk's velocity is smoothed with a Gaussian of ``body_smoothing_s``; its norm is the speed
``v(tau)``, its direction the walking heading ``theta(tau)`` (held while ``v < 0.2`` m/s, so that the
sway of a pause does not turn the body), its derivative the horizontal acceleration.

*Steps.* The cadence ``f = clip(f1 v^e, step_frequency_range_hz)`` with ``f1 = cadence_at_1mps_hz``
times a per-walker factor and ``e = cadence_speed_exponent`` (``f ~ sqrt(v)``: 1.2 Hz at 0.5 m/s,
1.75 Hz at 1 m/s, 2.1 Hz at 1.4 m/s, as in gait studies), so a step is ``L = v / f`` long. The step
phase ``phi = 2 pi int f dt``. The vertical acceleration is

``a_up = (A / 2) (cos phi + h cos 2 phi)``,   ``A = s (1 + j_k) (L / k)^4``

(``h = heel_strike_harmonic_ratio``, ``k = weinberg_k``, ``s`` a per-walker factor, ``j_k`` a per-step
jitter): Weinberg's law read backwards, so that the Weinberg estimate of PDR recovers ``L``. The default
``k = 0.41`` is *tuned*: with it, :func:`~w2m_core.odometry.pdr_walk` with its defaults (``K = 0.4325``,
fitted on real ILC recordings, and a 2.5 Hz low-pass that takes some of the amplitude) measures
straight walks of a steady walker (no per-walker or per-step variation) at 0.8-1.4 m/s within -6 % to
+2 % (the higher the cadence, the more the low-pass takes). The spans of detected steps after that
low-pass are about 3.5-6.5 m/s^2 at 1.0-1.4 m/s; the real ILC site-1 recordings show 4-9 m/s^2, for
the longer steps (0.6-0.75 m) of their surveyors. Slow steps have small spans: below about 0.75 m/s
(steps under 0.5 m) the peaks stay under a fixed 1.0 m/s^2 step threshold; PDR's adaptive detector
(:mod:`w2m_core.odometry`) still finds them down to about 0.5 m/s, but a walker slowing hard for a
turn (about 0.3 m/s) leaves peaks too small to tell from fiddling, and those steps are lost. Forward and lateral accelerations follow the steps (``forward_accel_ratio``,
``lateral_sway_ratio``; lateral at half the cadence).

*Device pose.* Yaw ``theta + rho - pi/2 + offset`` (the phone's top points along the walk; ``offset``
from ``heading_offset_range_rad`` plus a slow variation), pitch and roll drawn per walk and varying
slowly (``tilt_variation_std_rad``, correlation ``pose_corr_time_s``), plus a yaw sway at half the
cadence and a pitch bob at the cadence, both growing with the step length. While standing still the hand
"fiddles" (small random rotations and accelerations, ``fiddle_*``) and, with probability
``pocket_prob`` at each end, the phone is taken out of (put into) a pocket: a minimum-jerk rotation from
(to) a vertical pose and a lift of ``pocket_lift_m`` over ``pocket_transfer_s``.

*Sensors* (all at ``rate_hz``, on whole milliseconds, the same times for the four sensors as in the
ILC logs): accelerometer ``R^T (a + g e_z) + b_a + n_a``, gyroscope ``omega + b_g + n_g`` with ``omega``
the body rate of the pose ``R`` (finite differences of consecutive poses), magnetometer ``R^T B +
n_m`` with ``B`` the Earth field (``mag_field_ut``, ``mag_inclination_rad``) plus a slowly varying
indoor disturbance, rotation vector ``Rz(psi) E R`` with ``psi`` a heading random walk plus white noise
and ``E`` a small slowly varying tilt error. Values are rounded to the decimals
:func:`write_android_log` writes (7; 9 for the rotation vector), so a write/read round trip is exact to
the last bit or two. ``TYPE_WAYPOINT`` ground truth: the walk's positions (walk frame, not rotated by
``rho``) at the start of walking, every ``waypoint_interval_range_s`` and at the end of walking, so
``log.waypoints.t_s[0]`` is the Unix time of the walk's first sample.

References
----------
Weinberg, H. "Using the ADXL202 in Pedometer and Personal Navigation Applications." Analog Devices
application note AN-602, 2002.

Grieve, D. W., Gear, R. J. "The relationships between length of stride, step frequency, time of swing
and speed of walking for children and adults." Ergonomics 9(5), 1966.

Flash, T., Hogan, N. "The coordination of arm movements: an experimentally confirmed mathematical
model." Journal of Neuroscience 5(7), 1985 (the minimum-jerk profile of the pocket moves).
"""

from __future__ import annotations

import dataclasses
import gzip
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from w2m_core.errors import InvalidInputError
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Walk, Waypoints

__all__ = [
    "GRAVITY_MPS2",
    "SIMULATED_PATH",
    "ImuSimParams",
    "rigid_align_to_truth",
    "simulate_imu",
    "write_android_log",
]

F64 = NDArray[np.float64]
PathLike = str | os.PathLike[str]

GRAVITY_MPS2 = 9.80665
SIMULATED_PATH = Path("<simulated>")

_IMU_DECIMALS = 7  # accelerometer, gyroscope, magnetometer (and their uncalibrated variants)
_RV_DECIMALS = 9  # rotation vector x, y, z
_WAYPOINT_DECIMALS = 6
_BODY_RATE_HZ = 100.0  # internal grid for smoothing the walk's velocity
_HOLD_SPEED_MPS = 0.2  # below this the walking heading is held
_FIDDLE_TAPER_S = 0.5  # fiddling fades out over this time before walking starts (and in after)
_ANDROID_VERSION = "w2m-imu-sim-1"


def _check_range(name: str, r: tuple[float, float], lo: float = -math.inf, hi: float = math.inf) -> None:
    a, b = float(r[0]), float(r[1])
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise InvalidInputError(f"{name}={r}; expected a finite (low, high) pair with low <= high")
    if a < lo or b > hi:
        raise InvalidInputError(f"{name}={r}; both ends must lie in [{lo}, {hi}]")


@dataclass(frozen=True, slots=True)
class ImuSimParams:
    """Parameters of :func:`simulate_imu` (see the module docstring for the model).

    Ranges ``(low, high)`` are drawn uniformly once per walk.

    Attributes
    ----------
    rate_hz : sampling rate of the four sensors, hertz, in [20, 200].
    start_unix_s : Unix time of the first event, seconds (rounded to the millisecond).
    still_start_range_s, still_end_range_s : standing still before and after walking, seconds (>= 0).
    cadence_at_1mps_hz : step frequency at 1 m/s, hertz.
    cadence_speed_exponent : ``e`` in ``f = f1 v^e``, in [0, 1].
    step_frequency_range_hz : the cadence is clipped to this range, hertz.
    walker_cadence_scale_range : per-walker factor on ``cadence_at_1mps_hz``.
    cadence_jitter_frac : relative standard deviation of the slow cadence variation.
    weinberg_k : the walker's Weinberg constant ``k``, metres per (m/s^2)^(1/4): a step of length
        ``L`` has a vertical acceleration of ``(L / k)^4`` m/s^2 peak to peak (fundamental).
    walker_amplitude_scale_range : per-walker factor ``s`` on that amplitude.
    step_amplitude_jitter_frac : relative standard deviation of the per-step amplitude.
    heel_strike_harmonic_ratio : amplitude of the second harmonic relative to the fundamental.
    forward_accel_ratio : forward acceleration amplitude relative to the vertical one.
    lateral_sway_ratio : lateral acceleration amplitude (at half the cadence) relative to the vertical one.
    yaw_sway_amplitude_rad : yaw sway of the phone at half the cadence, radians (at a 0.6 m step).
    pitch_bob_amplitude_rad : pitch bob at the cadence, radians (at a 0.6 m step).
    body_smoothing_s : standard deviation of the Gaussian smoothing of the walk's velocity, seconds.
    pitch_range_rad : pitch of the phone (top raised above horizontal), radians, in (-pi/2, pi/2).
    roll_range_rad : roll of the phone, radians, in (-pi/2, pi/2).
    heading_offset_range_rad : yaw of the phone's top relative to the walking direction, radians.
    tilt_variation_std_rad : standard deviation of the slow variation of pitch and roll, radians.
    heading_offset_variation_std_rad : standard deviation of the slow variation of the offset, radians.
    pose_corr_time_s : correlation time of those slow variations, seconds.
    walk_frame_rotation_range_rad : angle ``rho`` of the walk frame's x axis, counter-clockwise from
        east, radians.
    fiddle_angle_std_rad : standard deviation of the hand's rotations while standing still, radians.
    fiddle_accel_std_mps2 : standard deviation of the hand's accelerations while standing still, m/s^2.
    pocket_prob : probability, at each end, that the phone comes out of (goes into) a pocket.
    pocket_transfer_s : duration of that move, seconds.
    pocket_lift_m : height the phone is lifted from the pocket to the hand, metres.
    accel_noise_std_mps2 : white noise of the accelerometer, m/s^2.
    accel_bias_std_mps2 : per-axis constant accelerometer bias, standard deviation, m/s^2.
    gyro_noise_std_radps : white noise of the gyroscope, rad/s.
    gyro_bias_std_radps : per-axis constant gyroscope bias, standard deviation, rad/s.
    mag_field_ut : strength of the Earth's magnetic field, microtesla.
    mag_inclination_rad : its inclination below the horizontal (northern hemisphere > 0), radians.
    mag_noise_std_ut : white noise of the magnetometer, microtesla.
    mag_disturbance_std_ut : per-axis indoor disturbance (slowly varying), standard deviation, microtesla.
    mag_disturbance_corr_s : correlation time of the disturbance, seconds.
    rv_heading_rw_rad_per_sqrt_s : heading random walk of the rotation vector, rad per sqrt(second).
    rv_heading_noise_std_rad : white heading noise of the rotation vector, radians.
    rv_tilt_error_std_rad : slowly varying tilt error of the rotation vector, radians.
    waypoint_interval_range_s : time between ground-truth waypoints, seconds (> 0).
    """

    rate_hz: float = 50.0
    start_unix_s: float = 1.6e9
    still_start_range_s: tuple[float, float] = (2.0, 4.0)
    still_end_range_s: tuple[float, float] = (2.0, 4.0)
    cadence_at_1mps_hz: float = 1.75
    cadence_speed_exponent: float = 0.5
    step_frequency_range_hz: tuple[float, float] = (1.2, 2.4)
    walker_cadence_scale_range: tuple[float, float] = (0.95, 1.05)
    cadence_jitter_frac: float = 0.03
    weinberg_k: float = 0.41
    walker_amplitude_scale_range: tuple[float, float] = (0.85, 1.15)
    step_amplitude_jitter_frac: float = 0.1
    heel_strike_harmonic_ratio: float = 0.3
    forward_accel_ratio: float = 0.4
    lateral_sway_ratio: float = 0.25
    yaw_sway_amplitude_rad: float = 0.03
    pitch_bob_amplitude_rad: float = 0.01
    body_smoothing_s: float = 0.15
    pitch_range_rad: tuple[float, float] = (0.1, 0.6)
    roll_range_rad: tuple[float, float] = (-0.15, 0.15)
    heading_offset_range_rad: tuple[float, float] = (-0.1, 0.1)
    tilt_variation_std_rad: float = 0.04
    heading_offset_variation_std_rad: float = 0.02
    pose_corr_time_s: float = 3.0
    walk_frame_rotation_range_rad: tuple[float, float] = (-math.pi, math.pi)
    fiddle_angle_std_rad: float = 0.03
    fiddle_accel_std_mps2: float = 0.15
    pocket_prob: float = 0.0
    pocket_transfer_s: float = 1.2
    pocket_lift_m: float = 0.4
    accel_noise_std_mps2: float = 0.03
    accel_bias_std_mps2: float = 0.05
    gyro_noise_std_radps: float = 0.005
    gyro_bias_std_radps: float = 0.003
    mag_field_ut: float = 50.0
    mag_inclination_rad: float = 1.0
    mag_noise_std_ut: float = 0.4
    mag_disturbance_std_ut: float = 4.0
    mag_disturbance_corr_s: float = 3.0
    rv_heading_rw_rad_per_sqrt_s: float = 0.003
    rv_heading_noise_std_rad: float = 0.005
    rv_tilt_error_std_rad: float = 0.01
    waypoint_interval_range_s: tuple[float, float] = (4.0, 6.0)

    def __post_init__(self) -> None:
        half_pi = math.pi / 2
        _check_range("still_start_range_s", self.still_start_range_s, lo=0.0, hi=3600.0)
        _check_range("still_end_range_s", self.still_end_range_s, lo=0.0, hi=3600.0)
        _check_range("step_frequency_range_hz", self.step_frequency_range_hz, lo=0.3, hi=4.0)
        _check_range("walker_cadence_scale_range", self.walker_cadence_scale_range, lo=0.5, hi=2.0)
        _check_range("walker_amplitude_scale_range", self.walker_amplitude_scale_range, lo=0.1, hi=10.0)
        _check_range("pitch_range_rad", self.pitch_range_rad, lo=-half_pi + 0.1, hi=half_pi - 0.1)
        _check_range("roll_range_rad", self.roll_range_rad, lo=-half_pi + 0.1, hi=half_pi - 0.1)
        _check_range("heading_offset_range_rad", self.heading_offset_range_rad, lo=-half_pi, hi=half_pi)
        _check_range("walk_frame_rotation_range_rad", self.walk_frame_rotation_range_rad)
        _check_range("waypoint_interval_range_s", self.waypoint_interval_range_s, lo=0.05)
        checks: list[tuple[str, float, bool]] = [
            ("rate_hz", self.rate_hz, 20.0 <= self.rate_hz <= 200.0),
            ("start_unix_s", self.start_unix_s, 0.0 <= self.start_unix_s < 1e11),
            ("cadence_at_1mps_hz", self.cadence_at_1mps_hz, 0.5 <= self.cadence_at_1mps_hz <= 3.0),
            (
                "cadence_speed_exponent",
                self.cadence_speed_exponent,
                0.0 <= self.cadence_speed_exponent <= 1.0,
            ),
            ("cadence_jitter_frac", self.cadence_jitter_frac, 0.0 <= self.cadence_jitter_frac <= 0.3),
            ("weinberg_k", self.weinberg_k, 0.05 <= self.weinberg_k <= 2.0),
            (
                "step_amplitude_jitter_frac",
                self.step_amplitude_jitter_frac,
                0.0 <= self.step_amplitude_jitter_frac <= 0.5,
            ),
            (
                "heel_strike_harmonic_ratio",
                self.heel_strike_harmonic_ratio,
                0.0 <= self.heel_strike_harmonic_ratio <= 1.0,
            ),
            ("forward_accel_ratio", self.forward_accel_ratio, 0.0 <= self.forward_accel_ratio <= 2.0),
            ("lateral_sway_ratio", self.lateral_sway_ratio, 0.0 <= self.lateral_sway_ratio <= 2.0),
            (
                "yaw_sway_amplitude_rad",
                self.yaw_sway_amplitude_rad,
                0.0 <= self.yaw_sway_amplitude_rad <= 0.5,
            ),
            (
                "pitch_bob_amplitude_rad",
                self.pitch_bob_amplitude_rad,
                0.0 <= self.pitch_bob_amplitude_rad <= 0.5,
            ),
            ("body_smoothing_s", self.body_smoothing_s, 0.0 <= self.body_smoothing_s <= 2.0),
            (
                "tilt_variation_std_rad",
                self.tilt_variation_std_rad,
                0.0 <= self.tilt_variation_std_rad <= 0.3,
            ),
            (
                "heading_offset_variation_std_rad",
                self.heading_offset_variation_std_rad,
                0.0 <= self.heading_offset_variation_std_rad <= 0.3,
            ),
            ("pose_corr_time_s", self.pose_corr_time_s, self.pose_corr_time_s > 0.0),
            ("fiddle_angle_std_rad", self.fiddle_angle_std_rad, 0.0 <= self.fiddle_angle_std_rad <= 0.5),
            ("fiddle_accel_std_mps2", self.fiddle_accel_std_mps2, 0.0 <= self.fiddle_accel_std_mps2 <= 5.0),
            ("pocket_prob", self.pocket_prob, 0.0 <= self.pocket_prob <= 1.0),
            ("pocket_transfer_s", self.pocket_transfer_s, 0.2 <= self.pocket_transfer_s <= 10.0),
            ("pocket_lift_m", self.pocket_lift_m, 0.0 <= self.pocket_lift_m <= 2.0),
            ("accel_noise_std_mps2", self.accel_noise_std_mps2, 0.0 <= self.accel_noise_std_mps2 <= 5.0),
            ("accel_bias_std_mps2", self.accel_bias_std_mps2, 0.0 <= self.accel_bias_std_mps2 <= 2.0),
            ("gyro_noise_std_radps", self.gyro_noise_std_radps, 0.0 <= self.gyro_noise_std_radps <= 1.0),
            ("gyro_bias_std_radps", self.gyro_bias_std_radps, 0.0 <= self.gyro_bias_std_radps <= 0.5),
            ("mag_field_ut", self.mag_field_ut, 0.0 < self.mag_field_ut <= 200.0),
            (
                "mag_inclination_rad",
                self.mag_inclination_rad,
                -half_pi <= self.mag_inclination_rad <= half_pi,
            ),
            ("mag_noise_std_ut", self.mag_noise_std_ut, 0.0 <= self.mag_noise_std_ut <= 50.0),
            (
                "mag_disturbance_std_ut",
                self.mag_disturbance_std_ut,
                0.0 <= self.mag_disturbance_std_ut <= 100.0,
            ),
            ("mag_disturbance_corr_s", self.mag_disturbance_corr_s, self.mag_disturbance_corr_s > 0.0),
            (
                "rv_heading_rw_rad_per_sqrt_s",
                self.rv_heading_rw_rad_per_sqrt_s,
                0.0 <= self.rv_heading_rw_rad_per_sqrt_s <= 0.5,
            ),
            (
                "rv_heading_noise_std_rad",
                self.rv_heading_noise_std_rad,
                0.0 <= self.rv_heading_noise_std_rad <= 0.5,
            ),
            ("rv_tilt_error_std_rad", self.rv_tilt_error_std_rad, 0.0 <= self.rv_tilt_error_std_rad <= 0.3),
        ]
        for name, value, ok in checks:
            if not (ok and math.isfinite(float(value))):
                raise InvalidInputError(f"{name}={value} is out of range; see ImuSimParams' docstring")


# --------------------------------------------------------------------------------------------------
# random signals


def _ou(rng: np.random.Generator, n: int, std: float, corr_s: float, dt_s: float) -> F64:
    """(n,) stationary first-order Gauss-Markov process sampled every ``dt_s``."""
    if std <= 0 or n == 0:
        return np.zeros(n)
    a = math.exp(-dt_s / corr_s)
    x = rng.normal(0.0, std * math.sqrt(1.0 - a * a), n)
    y0 = float(rng.normal(0.0, std))
    return np.asarray(lfilter([1.0], [1.0, -a], x, zi=[a * y0])[0], dtype=np.float64)


def _sines(
    rng: np.random.Generator, tau_s: F64, std: float, band_hz: tuple[float, float], n_sines: int = 6
) -> F64:
    """(n,) a sum of ``n_sines`` sinusoids with random frequencies in ``band_hz``, standard deviation ``std``."""
    if std <= 0:
        return np.zeros_like(tau_s)
    f = rng.uniform(*band_hz, n_sines)
    ph = rng.uniform(0.0, 2 * math.pi, n_sines)
    a = std * math.sqrt(2.0 / n_sines)
    return np.asarray(
        a * np.sin(2 * math.pi * f[None, :] * tau_s[:, None] + ph).sum(axis=1), dtype=np.float64
    )


def _min_jerk(u: F64) -> tuple[F64, F64]:
    """Minimum-jerk position ``10u^3 - 15u^4 + 6u^5`` and its second derivative in ``u``, ``u`` clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5, 60 * u - 180 * u**2 + 120 * u**3


# --------------------------------------------------------------------------------------------------
# the simulator


@dataclass(frozen=True, slots=True, eq=False)
class _Body:
    """Walker kinematics at the sensor times (world frame)."""

    heading_rad: F64  # (n,) walking direction, world frame, counter-clockwise from east
    speed_mps: F64  # (n,)
    acc_h_mps2: F64  # (n, 2) horizontal acceleration of the body, world frame


def _body(
    walk: Walk, tau_s: F64, still_start_s: float, still_end_s: float, rho: float, sigma_s: float
) -> _Body:
    """Speed, heading and horizontal acceleration of the walker at times ``tau_s`` (from walking start)."""
    tw = walk.t_s - walk.t_s[0]
    dur = float(tw[-1])
    dt = 1.0 / _BODY_RATE_HZ
    g = np.arange(-still_start_s - 1.0, dur + still_end_s + 1.0 + dt, dt)
    xy = np.stack([np.interp(g, tw, walk.xy_m[:, k]) for k in range(2)], axis=1)  # held at the ends
    c, s = math.cos(rho), math.sin(rho)
    xy = xy @ np.array([[c, s], [-s, c]])  # walk frame -> world frame (rotate by rho)
    vel = np.gradient(xy, dt, axis=0)
    if sigma_s > 0:
        vel = gaussian_filter1d(vel, sigma_s / dt, axis=0, mode="nearest")
    acc = np.gradient(vel, dt, axis=0)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    moving = speed > _HOLD_SPEED_MPS
    if moving.any():
        ang = np.arctan2(vel[:, 1], vel[:, 0])
        idx = np.where(moving, np.arange(g.size), 0)
        idx = np.maximum.accumulate(idx)
        idx[: int(np.argmax(moving))] = int(np.argmax(moving))
        heading = np.unwrap(ang[idx])
        heading = gaussian_filter1d(heading, max(sigma_s, 0.1) / dt, mode="nearest")
    else:
        d = walk.xy_m[-1] - walk.xy_m[0]
        heading = np.full(g.size, math.atan2(d[1], d[0]) + rho)
    return _Body(
        heading_rad=np.interp(tau_s, g, heading),
        speed_mps=np.interp(tau_s, g, speed),
        acc_h_mps2=np.stack([np.interp(tau_s, g, acc[:, k]) for k in range(2)], axis=1),
    )


def _round_ms(x_s: float) -> float:
    return round(x_s * 1000.0) / 1000.0


def simulate_imu(walk: Walk, rng: np.random.Generator, params: ImuSimParams = ImuSimParams()) -> ImuLog:
    """The IMU log of a phone held in front of a walker (see the module docstring for the model).

    Parameters
    ----------
    walk : the true walk; ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres, any frame.
    rng : random generator; the same seed and walk give the same log.
    params : simulation parameters.

    Returns
    -------
    :class:`~w2m_core.recordings.ImuLog` with accelerometer (m/s^2, device frame, gravity included),
    gyroscope (rad/s), magnetometer (microtesla) and rotation vector (unit quaternions ``(x, y, z, w)``
    with ``w >= 0``, device to world x east, y north, z up), all (m,) at ``params.rate_hz`` on whole
    milliseconds of Unix time from ``params.start_unix_s``; waypoints (walk frame) from the first to
    the last walk time, ``waypoints.t_s[0]`` being the Unix time of ``walk.t_s[0]``; a header as
    :func:`~w2m_core.recordings.read_android_log` would return it; ``report.path`` is
    :data:`SIMULATED_PATH` and its counts are those of the file :func:`write_android_log` writes.

    Shape
    -----
    ``m = floor((T0 + walk.duration_s + T1) * rate_hz) + 1`` events per sensor, ``T0`` and ``T1`` the
    drawn still durations (whole milliseconds).

    Examples
    --------
    >>> w = Walk(np.arange(0.0, 10.01, 0.1), np.c_[np.arange(0.0, 10.01, 0.1), np.zeros(101)])
    >>> log = simulate_imu(w, np.random.default_rng(0), ImuSimParams(still_start_range_s=(2.0, 2.0)))
    >>> round(float(log.waypoints.t_s[0] - log.accelerometer.t_s[0]), 3), round(log.accelerometer.rate_hz, 3)
    (2.0, 50.0)
    """
    p = params
    t0 = _round_ms(float(rng.uniform(*p.still_start_range_s)))
    t1 = _round_ms(float(rng.uniform(*p.still_end_range_s)))
    dur = walk.duration_s
    total = t0 + dur + t1
    n = math.floor(total * p.rate_hz + 1e-9) + 1
    rel_ms = np.round(np.arange(n) * (1000.0 / p.rate_hz)).astype(np.int64)
    start_ms = round(p.start_unix_s * 1000.0)
    tau = rel_ms / 1000.0 - t0  # seconds from the start of walking
    dt = 1.0 / p.rate_hz
    rho = float(rng.uniform(*p.walk_frame_rotation_range_rad))

    body = _body(walk, tau, t0, t1, rho, p.body_smoothing_s)
    v = body.speed_mps

    # ---- steps
    f1 = p.cadence_at_1mps_hz * float(rng.uniform(*p.walker_cadence_scale_range))
    f_step = np.clip(f1 * np.power(v, p.cadence_speed_exponent), *p.step_frequency_range_hz)
    f_step = f_step * np.clip(1.0 + _ou(rng, n, p.cadence_jitter_frac, 2.0, dt), 0.5, 1.5)
    step_m = v / f_step
    phase = (
        float(rng.uniform(0.0, 2 * math.pi))
        + 2 * math.pi * np.r_[0.0, np.cumsum(0.5 * (f_step[1:] + f_step[:-1]) * np.diff(tau))]
    )
    k_of = phase / (2 * math.pi)
    n_k = math.ceil(float(k_of[-1])) + 2
    jitter = np.clip(1.0 + p.step_amplitude_jitter_frac * rng.standard_normal(n_k), 0.3, None)
    scale = float(rng.uniform(*p.walker_amplitude_scale_range))
    a_pp = np.clip(scale * np.interp(k_of, np.arange(n_k), jitter) * (step_m / p.weinberg_k) ** 4, 0.0, 30.0)
    half = 0.5 * a_pp
    a_up = half * (np.cos(phase) + p.heel_strike_harmonic_ratio * np.cos(2 * phase))
    a_fwd = p.forward_accel_ratio * half * np.sin(phase)
    psi_lat = float(rng.uniform(0.0, 2 * math.pi))
    a_lat = p.lateral_sway_ratio * half * np.sin(0.5 * phase + psi_lat)
    th = body.heading_rad
    fwd = np.c_[np.cos(th), np.sin(th)]
    left = np.c_[-np.sin(th), np.cos(th)]
    acc_world = np.zeros((n, 3))
    acc_world[:, :2] = body.acc_h_mps2 + a_fwd[:, None] * fwd + a_lat[:, None] * left
    acc_world[:, 2] = a_up

    # ---- device pose
    intensity = np.clip(step_m / 0.6, 0.0, 1.5)
    corr = p.pose_corr_time_s
    yaw = (
        th
        - math.pi / 2
        + float(rng.uniform(*p.heading_offset_range_rad))
        + _ou(rng, n, p.heading_offset_variation_std_rad, corr, dt)
        + p.yaw_sway_amplitude_rad * intensity * np.sin(0.5 * phase + psi_lat + math.pi / 2)
    )
    pitch = (
        float(rng.uniform(*p.pitch_range_rad))
        + _ou(rng, n, p.tilt_variation_std_rad, corr, dt)
        + p.pitch_bob_amplitude_rad * intensity * np.sin(phase + float(rng.uniform(0.0, 2 * math.pi)))
    )
    roll = float(rng.uniform(*p.roll_range_rad)) + _ou(rng, n, p.tilt_variation_std_rad, corr, dt)
    # fiddling while standing still, fading out over _FIDDLE_TAPER_S at the walk's ends
    still_w = np.clip(-tau / _FIDDLE_TAPER_S, 0.0, 1.0) + np.clip((tau - dur) / _FIDDLE_TAPER_S, 0.0, 1.0)
    yaw = yaw + still_w * _sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    pitch = pitch + still_w * _sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    roll = roll + still_w * _sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    for k in range(3):
        acc_world[:, k] += still_w * _sines(rng, tau, p.fiddle_accel_std_mps2, (0.3, 2.0))
    rot = Rotation.from_euler("ZXY", np.c_[yaw, pitch, roll])
    rot, lift = _pockets(rng, rot, tau, t0, t1, dur, p)
    acc_world[:, 2] += lift

    # ---- sensors
    inv = rot.inv()
    accel = inv.apply(acc_world + np.array([0.0, 0.0, GRAVITY_MPS2]))
    accel += rng.normal(0.0, p.accel_bias_std_mps2, 3) + rng.normal(0.0, p.accel_noise_std_mps2, (n, 3))
    gyro = _body_rate(rot, tau) + rng.normal(0.0, p.gyro_bias_std_radps, 3)
    gyro += rng.normal(0.0, p.gyro_noise_std_radps, (n, 3))
    b_world = (
        np.array([0.0, math.cos(p.mag_inclination_rad), -math.sin(p.mag_inclination_rad)]) * p.mag_field_ut
    )
    disturbance = np.stack(
        [_ou(rng, n, p.mag_disturbance_std_ut, p.mag_disturbance_corr_s, dt) for _ in range(3)], axis=1
    )
    mag = inv.apply(b_world + disturbance) + rng.normal(0.0, p.mag_noise_std_ut, (n, 3))
    psi = p.rv_heading_rw_rad_per_sqrt_s * np.cumsum(rng.standard_normal(n)) * math.sqrt(dt)
    psi += rng.normal(0.0, p.rv_heading_noise_std_rad, n)
    tilt = np.stack([_ou(rng, n, p.rv_tilt_error_std_rad, 5.0, dt) for _ in range(2)] + [np.zeros(n)], axis=1)
    rv = Rotation.from_euler("z", psi[:, None]) * Rotation.from_rotvec(tilt) * rot
    quat = _quantised_quaternion(rv.as_quat())

    # ---- ground truth and the log
    wp_rel = _waypoint_times(rng, dur, p.waypoint_interval_range_s)
    wp_xy = np.stack([np.interp(walk.t_s[0] + wp_rel, walk.t_s, walk.xy_m[:, k]) for k in range(2)], axis=1)
    walk_start_ms = start_ms + round(t0 * 1000.0)
    t_s = (start_ms + rel_ms) / 1000.0
    waypoints = Waypoints(
        (walk_start_ms + np.round(wp_rel * 1000.0)) / 1000.0, np.round(wp_xy, _WAYPOINT_DECIMALS)
    )
    end_ms = start_ms + int(rel_ms[-1]) + 5
    header = MappingProxyType(
        {
            "startTime": str(start_ms),
            "Brand": "walk2map",
            "Model": "simulated",
            "VersionName": _ANDROID_VERSION,
            "endTime": str(end_ms),
        }
    )
    draft = ImuLog(
        accelerometer=SensorSeries(t_s, np.round(accel, _IMU_DECIMALS)),
        gyroscope=SensorSeries(t_s, np.round(gyro, _IMU_DECIMALS)),
        magnetometer=SensorSeries(t_s, np.round(mag, _IMU_DECIMALS)),
        rotation_vector=SensorSeries(t_s, quat),
        waypoints=waypoints,
        report=_empty_report(),
        start_time_s=start_ms / 1000.0,
        end_time_s=end_ms / 1000.0,
        phone_model="walk2map simulated",
        header=header,
    )
    return dataclasses.replace(draft, report=_report_of(draft))


def _pockets(
    rng: np.random.Generator, rot: Rotation, tau: F64, t0: float, t1: float, dur: float, p: ImuSimParams
) -> tuple[Rotation, F64]:
    """Take the phone out of a pocket at the start and put it back at the end (each with ``pocket_prob``).

    Returns the new poses and the (n,) vertical acceleration of the lift, m/s^2.
    """
    lift = np.zeros_like(tau)
    tp = p.pocket_transfer_s
    for at_start, still in ((True, t0), (False, t1)):
        if not (float(rng.uniform()) < p.pocket_prob and still >= tp + 0.6):
            continue
        slack = still - tp - 0.5
        if at_start:
            a = -still + float(rng.uniform(0.1, 1.0)) * slack
            u = (tau - a) / tp  # 0 in the pocket, 1 in the hand
        else:
            a = dur + 0.5 + float(rng.uniform(0.0, 0.9)) * slack
            u = 1.0 - (tau - a) / tp  # 1 in the hand, 0 in the pocket
        s, s2 = _min_jerk(u)
        inside = (u > 0.0) & (u < 1.0)
        lift += np.where(inside, p.pocket_lift_m * s2 / tp**2, 0.0)  # same sign both ways: (du/dtau)^2
        k_ref = int(np.argmin(np.abs(tau - (a + (tp if at_start else 0.0)))))
        yaw_ref = float(rot[k_ref].as_euler("ZXY")[0])
        pocket = Rotation.from_euler(
            "ZXY",
            [
                yaw_ref + float(rng.uniform(-math.pi, math.pi)),
                float(rng.choice([-1.0, 1.0])) * math.pi / 2 + float(rng.normal(0.0, 0.2)),
                float(rng.normal(0.0, 0.3)),
            ],
        )
        rel = (pocket.inv() * rot).as_rotvec()
        rot = pocket * Rotation.from_rotvec(s[:, None] * rel)
    return rot, lift


def _body_rate(rot: Rotation, tau: F64) -> F64:
    """(n, 3) angular velocity in the body (device) frame, rad/s, from consecutive poses."""
    n = tau.shape[0]
    if n < 2:
        return np.zeros((n, 3))
    mid = (rot[:-1].inv() * rot[1:]).as_rotvec() / np.diff(tau)[:, None]
    out = np.empty((n, 3))
    out[0], out[-1] = mid[0], mid[-1]
    out[1:-1] = 0.5 * (mid[:-1] + mid[1:])
    return out


def _quantised_quaternion(q: F64) -> F64:
    """(n, 4) quaternions ``(x, y, z, w)`` as they read back from the file: ``w >= 0``, x, y, z rounded."""
    q = np.where(q[:, 3:4] < 0, -q, q)
    xyz = np.round(q[:, :3], _RV_DECIMALS)
    w = np.sqrt(np.clip(1.0 - np.sum(xyz**2, axis=1), 0.0, None))
    out = np.c_[xyz, w]
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True), dtype=np.float64)


def _waypoint_times(rng: np.random.Generator, dur: float, interval_s: tuple[float, float]) -> F64:
    """Waypoint times from 0 to ``dur`` (both included), whole milliseconds, strictly increasing."""
    times = [0.0]
    while True:
        nxt = times[-1] + float(rng.uniform(*interval_s))
        if nxt >= dur - 0.5 * interval_s[0]:
            break
        times.append(nxt)
    times.append(dur)
    ms = np.unique(np.floor(np.asarray(times) * 1000.0 + 1e-6))
    return np.asarray(ms / 1000.0, dtype=np.float64)


def _empty_report() -> AndroidLogReport:
    empty: Mapping[str, int] = MappingProxyType({})
    return AndroidLogReport(SIMULATED_PATH, 0, empty, empty, empty, 0, 0)


# --------------------------------------------------------------------------------------------------
# the writer

# name -> (ImuLog attribute, Android sensor type code, decimals)
_WRITTEN: dict[str, tuple[str, int, int]] = {
    "TYPE_ACCELEROMETER": ("accelerometer", 1, _IMU_DECIMALS),
    "TYPE_MAGNETIC_FIELD": ("magnetometer", 2, _IMU_DECIMALS),
    "TYPE_GYROSCOPE": ("gyroscope", 4, _IMU_DECIMALS),
    "TYPE_ROTATION_VECTOR": ("rotation_vector", 11, _RV_DECIMALS),
    "TYPE_MAGNETIC_FIELD_UNCALIBRATED": ("magnetometer_uncalibrated", 14, _IMU_DECIMALS),
    "TYPE_GYROSCOPE_UNCALIBRATED": ("gyroscope_uncalibrated", 16, _IMU_DECIMALS),
    "TYPE_ACCELEROMETER_UNCALIBRATED": ("accelerometer_uncalibrated", 35, _IMU_DECIMALS),
}
_SENSOR_NAMES = {
    1: "Accelerometer",
    2: "Magnetometer",
    4: "Gyroscope",
    11: "Rotation Vector",
    14: "Magnetometer Uncalibrated",
    16: "Gyroscope Uncalibrated",
    35: "Accelerometer Uncalibrated",
}
_HEADER_GROUPS = (
    ("SiteID", "SiteName", "FloorId", "FloorName"),
    ("Brand", "Model", "AndroidName", "APILevel"),
)
_ACCURACY = "3"  # SensorManager.SENSOR_STATUS_ACCURACY_HIGH, as the ILC logs write it


def _to_ms(t_s: F64) -> NDArray[np.int64]:
    return np.asarray(np.round(np.asarray(t_s) * 1000.0), dtype=np.int64)


def _present(log: ImuLog) -> list[tuple[str, SensorSeries, int, int]]:
    """(type name, series, Android type code, decimals) of every non-empty series of ``log``."""
    out = []
    for name, (attr, code, decimals) in _WRITTEN.items():
        s = getattr(log, attr)
        if s is not None and s.n_samples:
            out.append((name, s, code, decimals))
    return out


def _start_end_ms(log: ImuLog) -> tuple[int, int]:
    times = [s.t_s for _, s, _, _ in _present(log)] + [log.waypoints.t_s]
    stamps = np.concatenate([_to_ms(t) for t in times]) if times else np.zeros(0, np.int64)
    first = int(stamps.min()) if stamps.size else 0
    last = int(stamps.max()) if stamps.size else 0
    start = round(log.start_time_s * 1000.0) if log.start_time_s is not None else first
    end = round(log.end_time_s * 1000.0) if log.end_time_s is not None else last
    return int(start), int(end)


def _header_lines(log: ImuLog) -> tuple[list[str], list[str]]:
    """The ``#`` lines before the data and after it."""
    start, end = _start_end_ms(log)
    pairs: dict[str, str] = {k: str(v) for k, v in log.header.items() if k not in ("startTime", "endTime")}
    if log.phone_model and "Brand" not in pairs and "Model" not in pairs:
        brand, _, model = log.phone_model.partition(" ")
        pairs["Brand"] = brand
        if model:
            pairs["Model"] = model
    head = [f"#\tstartTime:{start}"]
    used: set[str] = set()
    for group in _HEADER_GROUPS:
        keys = [k for k in group if k in pairs]
        if keys:
            head.append("#\t" + "\t".join(f"{k}:{pairs[k]}" for k in keys))
            used.update(keys)
    for _, _, code, _ in _present(log):
        head.append(
            f"#\ttype:{code}\tname:walk2map simulated {_SENSOR_NAMES[code]}\tversion:1\tvendor:walk2map"
            "\tresolution:1.0E-7\tpower:0.0\tmaximumRange:1000.0"
        )
    rest = [k for k in pairs if k not in used]
    if rest:
        head.append("#\t" + "\t".join(f"{k}:{pairs[k]}" for k in rest))
    return head, [f"#\tendTime:{end}"]


def _report_of(log: ImuLog, path: Path = SIMULATED_PATH) -> AndroidLogReport:
    """The report :func:`~w2m_core.recordings.read_android_log` gives for the file written from ``log``."""
    head, tail = _header_lines(log)
    rows = {name: s.n_samples for name, s, _, _ in _present(log)}
    if log.waypoints.n_points:
        rows["TYPE_WAYPOINT"] = log.waypoints.n_points
    empty: Mapping[str, int] = MappingProxyType({})
    n_header = len(head) + len(tail)
    return AndroidLogReport(
        path=path,
        n_lines=n_header + sum(rows.values()),
        rows_by_type=MappingProxyType(rows),
        skipped_by_type=empty,
        n_sorted_by_type=empty,
        n_header_lines=n_header,
        n_blank_lines=0,
    )


def _lines(name: str, t_s: F64, values: F64, decimals: int, accuracy: bool) -> list[str]:
    v = np.asarray(values, dtype=np.float64) + 0.0  # + 0.0 turns -0.0 into 0.0
    cols = "\t".join(f"{{:.{decimals}f}}" for _ in range(v.shape[1]))
    fmt = f"{{}}\t{name}\t{cols}" + (f"\t{_ACCURACY}" if accuracy else "")
    return [fmt.format(ms, *row) for ms, row in zip(_to_ms(t_s).tolist(), v.tolist(), strict=True)]


def write_android_log(log: ImuLog, path: PathLike) -> Path:
    r"""Write an :class:`~w2m_core.recordings.ImuLog` as an Android sensor log (ILC layout).

    One line per event, ``unix_ms<TAB>TYPE_...<TAB>values<TAB>accuracy`` (waypoints without the
    accuracy field), all sensors interleaved in time order (stable: at equal times in the order
    accelerometer, magnetometer, gyroscope, rotation vector, the uncalibrated variants, waypoints);
    ``#`` header lines before (``startTime``, the ``Brand``/``Model`` and other header pairs, one
    sensor description per sensor) and ``#\tendTime:...`` last, as in the ILC files. Times are
    rounded to whole milliseconds; values are written with 7 decimals (rotation vector 9,
    waypoints 6). The rotation vector is written as Android's x, y, z (the quaternion's vector part,
    sign chosen so that ``w >= 0``), from which the reader recomputes ``w``. A log from
    :func:`simulate_imu` reads back equal to it up to the last bit or two.

    The file is gzipped when its name ends in ``.gz``, and written to a temporary name in the same
    folder, then renamed into place.

    Parameters
    ----------
    log : the log to write; series may be empty (they are left out), the uncalibrated ones ``None``.
    path : the file to write; its folder must exist.

    Returns
    -------
    The path written.

    Raises
    ------
    InvalidInputError
        If the log has no accelerometer, gyroscope, magnetometer or rotation-vector event (the reader
        would refuse the file), or a series whose values have the wrong number of columns.

    Examples
    --------
    >>> import tempfile
    >>> from w2m_core.recordings import read_android_log
    >>> w = Walk(np.arange(0.0, 5.01, 0.1), np.c_[np.arange(0.0, 5.01, 0.1), np.zeros(51)])
    >>> log = simulate_imu(w, np.random.default_rng(1))
    >>> back = read_android_log(write_android_log(log, Path(tempfile.mkdtemp()) / "sim.txt.gz"))
    >>> bool(np.array_equal(back.accelerometer.values, log.accelerometer.values))
    True
    """
    p = Path(path)
    present = _present(log)
    main = {"TYPE_ACCELEROMETER", "TYPE_GYROSCOPE", "TYPE_MAGNETIC_FIELD", "TYPE_ROTATION_VECTOR"}
    if not any(name in main for name, _, _, _ in present):
        raise InvalidInputError(
            "the log has no accelerometer, gyroscope, magnetometer or rotation-vector event; "
            "an Android sensor log needs at least one"
        )
    lines: list[str] = []
    keys: list[NDArray[np.int64]] = []
    for order, (name, s, _, decimals) in enumerate(present):
        values = np.asarray(s.values, dtype=np.float64)
        need = 4 if name == "TYPE_ROTATION_VECTOR" else 6 if name.endswith("_UNCALIBRATED") else 3
        if values.shape[1] != need:
            raise InvalidInputError(f"{name} has {values.shape[1]} value columns, expected {need}")
        if name == "TYPE_ROTATION_VECTOR":
            q = values / np.linalg.norm(values, axis=1, keepdims=True)
            values = np.where(q[:, 3:4] < 0, -q, q)[:, :3]
        lines += _lines(name, s.t_s, values, decimals, accuracy=True)
        keys.append(np.c_[_to_ms(s.t_s), np.full(s.n_samples, order)])
    wp = log.waypoints
    if wp.n_points:
        lines += _lines("TYPE_WAYPOINT", wp.t_s, wp.xy_m, _WAYPOINT_DECIMALS, accuracy=False)
        keys.append(np.c_[_to_ms(wp.t_s), np.full(wp.n_points, len(present))])
    k = np.concatenate(keys)
    order_idx = np.lexsort((np.arange(k.shape[0]), k[:, 1], k[:, 0]))
    head, tail = _header_lines(log)
    text = "\n".join([*head, *(lines[i] for i in order_idx.tolist()), *tail]) + "\n"
    data = text.encode("utf-8")
    if p.name.lower().endswith(".gz"):
        data = gzip.compress(data, compresslevel=6, mtime=0)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


# --------------------------------------------------------------------------------------------------
# closed-loop scoring


def rigid_align_to_truth(estimate: Walk, truth: Walk, time_offset_s: float = 0.0) -> tuple[Walk, float]:
    """Move an estimated walk onto the true one by the least-squares rigid fit, and its RMSE.

    Both walks are compared at the true walk's sample times ``t`` (the estimate, linearly
    interpolated, at ``t + time_offset_s``); the rotation and translation (no scale, no reflection)
    minimising the squared distances are the 2-D Kabsch solution.

    Parameters
    ----------
    estimate : the estimated walk, (m,) times on its own clock, (m, 2) metres in its own frame.
    truth : the true walk, (n,) times, (n, 2) metres.
    time_offset_s : the estimate's clock minus the truth's clock, seconds; for a log of
        :func:`simulate_imu`, ``log.waypoints.t_s[0] - truth.t_s[0]``.

    Returns
    -------
    The estimate in the truth's frame and on the truth's clock, and the RMSE at the true walk's
    samples, metres.

    Examples
    --------
    >>> t = np.arange(5.0)
    >>> truth = Walk(t, np.c_[t, np.zeros(5)])
    >>> est = Walk(t + 100.0, np.c_[np.zeros(5), t] + 3.0)  # turned by 90 degrees, moved, 100 s later
    >>> moved, rmse = rigid_align_to_truth(est, truth, time_offset_s=100.0)
    >>> round(rmse, 9), np.round(moved.xy_m[-1], 9).tolist(), float(moved.t_s[0])
    (0.0, [4.0, 0.0], 0.0)
    """
    t = truth.t_s + time_offset_s
    e = np.stack([np.interp(t, estimate.t_s, estimate.xy_m[:, k]) for k in range(2)], axis=1)
    ec, tc = e.mean(axis=0), truth.xy_m.mean(axis=0)
    a, b = e - ec, truth.xy_m - tc
    h = a.T @ b
    theta = math.atan2(float(h[0, 1] - h[1, 0]), float(h[0, 0] + h[1, 1]))
    r = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    err = np.linalg.norm(a @ r.T - b, axis=1)
    moved = (estimate.xy_m - ec) @ r.T + tc
    return Walk(estimate.t_s - time_offset_s, moved), float(np.sqrt(np.mean(err**2)))
