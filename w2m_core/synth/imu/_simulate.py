"""The IMU log a phone held in front of a walker records (the model: :mod:`w2m_core.synth.imu`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from w2m_core.synth.imu._body import body_motion
from w2m_core.synth.imu._constants import (
    GRAVITY_MPS2,
    IMU_DECIMALS,
    RV_DECIMALS,
    SIMULATED_PATH,
    WAYPOINT_DECIMALS,
)
from w2m_core.synth.imu._params import ImuSimParams
from w2m_core.synth.imu._pose import body_rate, pockets
from w2m_core.synth.imu._signals import ou, sines
from w2m_core.synth.imu._writer import report_of
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Walk, Waypoints

__all__ = ["simulate_imu"]

F64 = NDArray[np.float64]

_FIDDLE_TAPER_S = 0.5  # fiddling fades out over this time before walking starts (and in after)
_ANDROID_VERSION = "w2m-imu-sim-1"


def _round_ms(x_s: float) -> float:
    return round(x_s * 1000.0) / 1000.0


def simulate_imu(walk: Walk, rng: np.random.Generator, params: ImuSimParams = ImuSimParams()) -> ImuLog:
    """The IMU log of a phone held in front of a walker (see :mod:`w2m_core.synth.imu` for the model).

    Parameters
    ----------
    walk : the true walk; ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres, any frame.
    rng : random generator; the same seed and walk give the same log.
    params : simulation parameters.

    Returns
    -------
    :class:`~w2m_core.types.ImuLog` with accelerometer (m/s^2, device frame, gravity included),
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

    body = body_motion(walk, tau, t0, t1, rho, p.body_smoothing_s)
    v = body.speed_mps

    # ---- steps
    f1 = p.cadence_at_1mps_hz * float(rng.uniform(*p.walker_cadence_scale_range))
    f_step = np.clip(f1 * np.power(v, p.cadence_speed_exponent), *p.step_frequency_range_hz)
    f_step = f_step * np.clip(1.0 + ou(rng, n, p.cadence_jitter_frac, 2.0, dt), 0.5, 1.5)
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
        + ou(rng, n, p.heading_offset_variation_std_rad, corr, dt)
        + p.yaw_sway_amplitude_rad * intensity * np.sin(0.5 * phase + psi_lat + math.pi / 2)
    )
    pitch = (
        float(rng.uniform(*p.pitch_range_rad))
        + ou(rng, n, p.tilt_variation_std_rad, corr, dt)
        + p.pitch_bob_amplitude_rad * intensity * np.sin(phase + float(rng.uniform(0.0, 2 * math.pi)))
    )
    roll = float(rng.uniform(*p.roll_range_rad)) + ou(rng, n, p.tilt_variation_std_rad, corr, dt)
    # fiddling while standing still, fading out over _FIDDLE_TAPER_S at the walk's ends
    still_w = np.clip(-tau / _FIDDLE_TAPER_S, 0.0, 1.0) + np.clip((tau - dur) / _FIDDLE_TAPER_S, 0.0, 1.0)
    yaw = yaw + still_w * sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    pitch = pitch + still_w * sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    roll = roll + still_w * sines(rng, tau, p.fiddle_angle_std_rad, (0.2, 1.5))
    for k in range(3):
        acc_world[:, k] += still_w * sines(rng, tau, p.fiddle_accel_std_mps2, (0.3, 2.0))
    rot = Rotation.from_euler("ZXY", np.c_[yaw, pitch, roll])
    rot, lift = pockets(rng, rot, tau, t0, t1, dur, p)
    acc_world[:, 2] += lift

    # ---- sensors
    inv = rot.inv()
    accel = inv.apply(acc_world + np.array([0.0, 0.0, GRAVITY_MPS2]))
    accel += rng.normal(0.0, p.accel_bias_std_mps2, 3) + rng.normal(0.0, p.accel_noise_std_mps2, (n, 3))
    gyro = body_rate(rot, tau) + rng.normal(0.0, p.gyro_bias_std_radps, 3)
    gyro += rng.normal(0.0, p.gyro_noise_std_radps, (n, 3))
    b_world = (
        np.array([0.0, math.cos(p.mag_inclination_rad), -math.sin(p.mag_inclination_rad)]) * p.mag_field_ut
    )
    disturbance = np.stack(
        [ou(rng, n, p.mag_disturbance_std_ut, p.mag_disturbance_corr_s, dt) for _ in range(3)], axis=1
    )
    mag = inv.apply(b_world + disturbance) + rng.normal(0.0, p.mag_noise_std_ut, (n, 3))
    psi = p.rv_heading_rw_rad_per_sqrt_s * np.cumsum(rng.standard_normal(n)) * math.sqrt(dt)
    psi += rng.normal(0.0, p.rv_heading_noise_std_rad, n)
    tilt = np.stack([ou(rng, n, p.rv_tilt_error_std_rad, 5.0, dt) for _ in range(2)] + [np.zeros(n)], axis=1)
    rv = Rotation.from_euler("z", psi[:, None]) * Rotation.from_rotvec(tilt) * rot
    quat = _quantised_quaternion(rv.as_quat())

    # ---- ground truth and the log
    wp_rel = _waypoint_times(rng, dur, p.waypoint_interval_range_s)
    wp_xy = np.stack([np.interp(walk.t_s[0] + wp_rel, walk.t_s, walk.xy_m[:, k]) for k in range(2)], axis=1)
    walk_start_ms = start_ms + round(t0 * 1000.0)
    t_s = (start_ms + rel_ms) / 1000.0
    waypoints = Waypoints(
        (walk_start_ms + np.round(wp_rel * 1000.0)) / 1000.0, np.round(wp_xy, WAYPOINT_DECIMALS)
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
        accelerometer=SensorSeries(t_s, np.round(accel, IMU_DECIMALS)),
        gyroscope=SensorSeries(t_s, np.round(gyro, IMU_DECIMALS)),
        magnetometer=SensorSeries(t_s, np.round(mag, IMU_DECIMALS)),
        rotation_vector=SensorSeries(t_s, quat),
        waypoints=waypoints,
        report=_empty_report(),
        start_time_s=start_ms / 1000.0,
        end_time_s=end_ms / 1000.0,
        phone_model="walk2map simulated",
        header=header,
    )
    return dataclasses.replace(draft, report=report_of(draft))


def _quantised_quaternion(q: F64) -> F64:
    """(n, 4) quaternions ``(x, y, z, w)`` as they read back from the file: ``w >= 0``, x, y, z rounded."""
    q = np.where(q[:, 3:4] < 0, -q, q)
    xyz = np.round(q[:, :3], RV_DECIMALS)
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
