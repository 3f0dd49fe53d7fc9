"""Phone orientation: the vertical acceleration and the heading of the phone's top, per sample.

With the Android rotation vector (a unit quaternion ``(x, y, z, w)`` rotating device-frame vectors
into the world frame, x east, y north, z up), the quaternions are made sign-continuous, linearly
interpolated at the grid times and renormalised; the vertical acceleration is ``a_up = (R a)_z - g``
and the heading is the direction of the device y axis (the phone's top) projected on the horizontal
plane, ``atan2(R_11, R_01)``.

Without rotation-vector events the fallback is a tilt-compensated gyroscope: the up direction in the
device frame is the low-passed accelerometer (gravity, cut-off ``PdrParams.gravity_lowpass_hz``),
``a_up`` is the accelerometer along it minus the norm of that gravity, and the heading rate is the
gyroscope's component along it, integrated (trapezoid rule) from ``pi / 2``. The walk's rotation is
then arbitrary and gyroscope drift is not corrected.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.odometry._params import PdrParams
from w2m_core.odometry._signal import lowpass, resample_xyz
from w2m_core.types import ImuLog, SensorSeries

__all__ = ["GRAVITY_MPS2", "interp_quat", "quat_to_matrix", "up_acceleration_and_heading"]

#: Standard gravity, m/s^2.
GRAVITY_MPS2 = 9.80665


def quat_to_matrix(q_xyzw: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrices of unit quaternions.

    Parameters
    ----------
    q_xyzw : (n, 4) quaternions ``(x, y, z, w)`` (normalised here).

    Returns
    -------
    (n, 3, 3) matrices ``R`` with ``v_world = R @ v_device``.
    """
    q = np.asarray(q_xyzw, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )


def interp_quat(t_s: NDArray[np.float64], rv: SensorSeries) -> NDArray[np.float64]:
    """Quaternions of ``rv`` at times ``t_s`` (sign-continuous linear interpolation, renormalised)."""
    q = np.array(rv.values, dtype=np.float64)
    flip = np.cumsum(np.r_[0, np.sum(q[1:] * q[:-1], axis=1) < 0]) % 2 == 1
    q[flip] *= -1.0
    out = np.stack([np.interp(t_s, rv.t_s, q[:, k]) for k in range(4)], axis=1)
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True), dtype=np.float64)


def up_acceleration_and_heading(
    log: ImuLog, t_s: NDArray[np.float64], acc_dev: NDArray[np.float64], rate_hz: float, params: PdrParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The vertical acceleration without gravity and the heading of the device y axis.

    Parameters
    ----------
    log : the recording; its rotation vector is used when ``params.use_rotation_vector`` and it has
        at least two events, its gyroscope otherwise.
    t_s : (n,) the uniform time grid, seconds.
    acc_dev : (n, 3) the accelerometer on that grid, device frame, m/s^2.
    rate_hz : the grid's rate, Hz.
    params : ``use_rotation_vector`` and ``gravity_lowpass_hz`` are used.

    Returns
    -------
    acc_up_mps2 : (n,) vertical acceleration without gravity, m/s^2.
    heading_rad : (n,) heading of the phone's top, radians counter-clockwise from the world x axis
        (east with the rotation vector; unwrapped, from ``pi / 2``, with the gyroscope).

    Raises
    ------
    InvalidInputError
        Neither rotation-vector (when used) nor gyroscope events.
    """
    rv = log.rotation_vector
    if params.use_rotation_vector and rv.n_samples >= 2:
        r = quat_to_matrix(interp_quat(t_s, rv))
        acc_up = np.einsum("nj,nj->n", r[:, 2, :], acc_dev) - GRAVITY_MPS2
        heading = np.arctan2(r[:, 1, 1], r[:, 0, 1])
        return acc_up, heading
    gyro = log.gyroscope
    if gyro.n_samples < 2:
        raise InvalidInputError(
            f"{log.path}: neither rotation-vector nor gyroscope events; PDR needs one of them for headings"
        )
    g_dev = np.stack(
        [lowpass(acc_dev[:, k], rate_hz, params.gravity_lowpass_hz, 2) for k in range(3)], axis=1
    )
    up = g_dev / np.maximum(np.linalg.norm(g_dev, axis=1, keepdims=True), 1e-9)
    acc_up = np.einsum("nj,nj->n", up, acc_dev) - np.linalg.norm(g_dev, axis=1)
    yaw_rate = np.einsum("nj,nj->n", up, resample_xyz(t_s, gyro))
    heading = np.pi / 2 + np.r_[0.0, np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * np.diff(t_s))]
    return acc_up, heading
