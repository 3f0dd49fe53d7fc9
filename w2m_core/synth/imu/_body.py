"""The walker's body: speed, walking heading and horizontal acceleration from a walk."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d

from w2m_core.types import Walk

F64 = NDArray[np.float64]

_BODY_RATE_HZ = 100.0  # internal grid for smoothing the walk's velocity
_HOLD_SPEED_MPS = 0.2  # below this the walking heading is held


@dataclass(frozen=True, slots=True, eq=False)
class Body:
    """Walker kinematics at the sensor times (world frame)."""

    heading_rad: F64  # (n,) walking direction, world frame, counter-clockwise from east
    speed_mps: F64  # (n,)
    acc_h_mps2: F64  # (n, 2) horizontal acceleration of the body, world frame


def body_motion(
    walk: Walk, tau_s: F64, still_start_s: float, still_end_s: float, rho: float, sigma_s: float
) -> Body:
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
    return Body(
        heading_rad=np.interp(tau_s, g, heading),
        speed_mps=np.interp(tau_s, g, speed),
        acc_h_mps2=np.stack([np.interp(tau_s, g, acc[:, k]) for k in range(2)], axis=1),
    )
