"""The phone's pose over time: pocket moves at the ends of a log, and the body rate of a pose sequence."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from w2m_core.synth.imu._params import ImuSimParams
from w2m_core.synth.imu._signals import min_jerk

F64 = NDArray[np.float64]


def pockets(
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
        s, s2 = min_jerk(u)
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


def body_rate(rot: Rotation, tau: F64) -> F64:
    """(n, 3) angular velocity in the body (device) frame, rad/s, from consecutive poses."""
    n = tau.shape[0]
    if n < 2:
        return np.zeros((n, 3))
    mid = (rot[:-1].inv() * rot[1:]).as_rotvec() / np.diff(tau)[:, None]
    out = np.empty((n, 3))
    out[0], out[-1] = mid[0], mid[-1]
    out[1:-1] = 0.5 * (mid[:-1] + mid[1:])
    return out
