"""Errors of inertial odometry, to make a simulated walk look measured."""

from __future__ import annotations

import numpy as np

from w2m_core.synth._noise import gauss_markov
from w2m_core.synth.walks._params import OdometryErrorParams
from w2m_core.types import Walk

__all__ = ["apply_odometry_error"]


def apply_odometry_error(
    walk: Walk, rng: np.random.Generator, params: OdometryErrorParams = OdometryErrorParams()
) -> Walk:
    """A "measured-like" copy of a walk: still periods, heading drift, scale error, position noise.

    The walk is extended by standing still (with hand jitter) for a time drawn in
    ``still_start_range_s`` before and ``still_end_range_s`` after, at the walk's median sampling
    interval. Every displacement ``d_k`` of the extended walk becomes ``(1 + e) R(psi(t_k)) d_k`` with
    ``psi(t) = b t + sigma W(t)`` (``t`` from the first sample, at the middle of the step), and the
    result is integrated from the first position. Finally a correlated position noise is added.

    For a straight walk at constant speed with ``sigma = e = 0`` and no still periods, the final
    heading turns by ``b T`` and the end point, seen from the start, by ``b T / 2``.

    Parameters
    ----------
    walk : the true walk.
    rng : random generator.
    params : error parameters.

    Returns
    -------
    Walk starting at ``walk.t_s[0]``, with ``round(still / dt)`` extra samples at each end.
    """
    t = walk.t_s
    xy = walk.xy_m
    dt = float(np.median(np.diff(t)))
    n0 = round(float(rng.uniform(*params.still_start_range_s)) / dt)
    n1 = round(float(rng.uniform(*params.still_end_range_s)) / dt)
    t_ext = np.concatenate(
        [t[0] + dt * np.arange(n0), t + n0 * dt, t[-1] + n0 * dt + dt * np.arange(1, n1 + 1)]
    )
    xy_ext = np.concatenate([np.repeat(xy[:1], n0, axis=0), xy, np.repeat(xy[-1:], n1, axis=0)])
    if params.jitter_std_m > 0:
        taper_n = max(1, round(0.5 / dt))
        if n0:
            w0 = np.minimum(1.0, (n0 - np.arange(n0)) / taper_n)
            xy_ext[:n0] += w0[:, None] * gauss_markov(rng, n0, 2, params.jitter_std_m, 0.3, dt)
        if n1:
            w1 = np.minimum(1.0, np.arange(1, n1 + 1) / taper_n)
            xy_ext[-n1:] += w1[:, None] * gauss_markov(rng, n1, 2, params.jitter_std_m, 0.3, dt)
    d = np.diff(xy_ext, axis=0)
    tau = 0.5 * (t_ext[:-1] + t_ext[1:]) - t_ext[0]
    b = float(rng.uniform(*params.heading_bias_range_rad_per_s))
    psi = b * tau
    if params.heading_rw_rad_per_sqrt_s > 0:
        dtau = np.diff(np.concatenate([[0.0], tau]))
        psi = (
            psi + np.cumsum(rng.normal(0.0, 1.0, tau.size) * np.sqrt(dtau)) * params.heading_rw_rad_per_sqrt_s
        )
    scale = 1.0 + float(rng.uniform(*params.scale_error_range))
    cs, sn = np.cos(psi), np.sin(psi)
    d_err = scale * np.stack([cs * d[:, 0] - sn * d[:, 1], sn * d[:, 0] + cs * d[:, 1]], axis=1)
    out = xy_ext[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(d_err, axis=0)])
    out += gauss_markov(rng, out.shape[0], 2, params.noise_std_m, params.noise_corr_time_s, dt)
    return Walk(t_ext, out)
