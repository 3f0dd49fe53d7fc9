"""Closed-loop scoring: an estimated walk moved onto the true one by the least-squares rigid fit."""

from __future__ import annotations

import math

import numpy as np

from w2m_core.types import Walk

__all__ = ["rigid_align_to_truth"]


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
