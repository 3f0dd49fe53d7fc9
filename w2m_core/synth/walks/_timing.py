"""Timing of a path: a walker's speed along it, slowing for turns and pauses, sampled at a fixed rate."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.synth.walks._params import WalkSimParams
from w2m_core.synth.walks._polyline import dedupe
from w2m_core.types import Walk

__all__ = ["time_path"]

F64 = NDArray[np.float64]


def _ramp(x: F64, length_m: float, floor: float) -> F64:
    if length_m <= 0:
        return np.ones_like(x)
    return np.minimum(1.0, floor + (1.0 - floor) * np.maximum(x, 0.0) / length_m)


def time_path(path_m: F64, rng: np.random.Generator, params: WalkSimParams = WalkSimParams()) -> Walk:
    """A timed walk along a path.

    The speed ``v(s) = v0 (1 + a n(s)) g(s)`` along arc length ``s``: ``v0`` drawn in
    ``speed_range_mps``, ``n`` a slow sum of sinusoids in [-1, 1] with ``a = speed_variation_frac``
    (clipped to the speed range), and ``g`` the slowing factor, the least of: a linear ramp from
    ``min_speed_factor`` to 1 over ``ramp_m`` after the start, before the end and around every pause,
    and ``1 - (1 - min_speed_factor) (turn / pi) ** 1.5`` where ``turn`` is the heading change over
    ``+- turn_window_m``. Pauses (Poisson, ``pause_prob_per_s`` per second walked, each lasting a time
    drawn in ``pause_range_s``) stand still with a small sway. The walk is sampled at a rate drawn in
    ``rate_range_hz``, from ``t = 0``.

    Parameters
    ----------
    path_m : (k, 2) polyline vertices, metres.
    rng : random generator.
    params : simulation parameters.

    Returns
    -------
    Walk with ``t_s`` (n,) from 0 at a constant rate and ``xy_m`` (n, 2) on the path (plus sway).

    Raises
    ------
    InvalidInputError
        If ``path_m`` is not a finite (k, 2) array of positive length.

    Examples
    --------
    >>> p = WalkSimParams(speed_range_mps=(1.0, 1.0), speed_variation_frac=0.0, rate_range_hz=(10.0, 10.0),
    ...                   pause_prob_per_s=0.0, ramp_m=0.0)
    >>> w = time_path(np.array([[0.0, 0.0], [20.0, 0.0]]), np.random.default_rng(0), p)
    >>> round(w.duration_s, 6), w.n_samples
    (20.0, 201)
    """
    p = np.asarray(path_m, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise InvalidInputError(f"path_m has shape {p.shape}, expected (k, 2) with k >= 2")
    if not np.all(np.isfinite(p)):
        raise InvalidInputError("path_m contains NaN or inf")
    p = dedupe(p)
    if p.shape[0] < 2:
        raise InvalidInputError("path_m has zero length; a walk needs to move")
    seg = np.hypot(*np.diff(p, axis=0).T)
    s_v = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s_v[-1])
    f0 = params.min_speed_factor
    n_s = max(3, math.ceil(total / 0.05) + 1)
    s = np.linspace(0.0, total, n_s)
    x, y = np.interp(s, s_v, p[:, 0]), np.interp(s, s_v, p[:, 1])
    # heading change over a window -> slowing at turns
    hd = np.unwrap(np.arctan2(np.diff(y), np.diff(x)))
    s_mid = 0.5 * (s[:-1] + s[1:])
    w = params.turn_window_m
    turn = np.abs(np.interp(s + w, s_mid, hd) - np.interp(s - w, s_mid, hd))
    g = 1.0 - (1.0 - f0) * np.clip(turn / math.pi, 0.0, 1.0) ** 1.5
    g = np.minimum(g, np.minimum(_ramp(s, params.ramp_m, f0), _ramp(total - s, params.ramp_m, f0)))
    # base speed with slow variation
    lo, hi = params.speed_range_mps
    v0 = float(rng.uniform(lo, hi))
    lam = rng.uniform(*params.speed_wavelength_range_m, 3)
    ph = rng.uniform(0.0, 2 * math.pi, 3)
    amp = rng.uniform(0.5, 1.0, 3)
    wave = (amp[:, None] * np.sin(2 * math.pi * s[None, :] / lam[:, None] + ph[:, None])).sum(0) / amp.sum()
    v_base = np.clip(v0 * (1.0 + params.speed_variation_frac * wave), lo, hi)
    # pauses, drawn uniformly in walking time
    inv_v = 1.0 / (v_base * g)
    t1 = np.concatenate([[0.0], np.cumsum(np.diff(s) * 0.5 * (inv_v[:-1] + inv_v[1:]))])
    n_p = int(rng.poisson(params.pause_prob_per_s * t1[-1]))
    t_p = np.sort(rng.uniform(0.05 * t1[-1], 0.95 * t1[-1], n_p))
    s_p = np.interp(t_p, t1, s)
    dwell = rng.uniform(*params.pause_range_s, n_p)
    s_all = np.union1d(s, s_p)
    g_all = np.interp(s_all, s, g)
    vb_all = np.interp(s_all, s, v_base)
    if n_p:
        gap = np.min(np.abs(s_all[:, None] - s_p[None, :]), axis=1)
        g_all = np.minimum(g_all, _ramp(gap, params.ramp_m, f0))
    inv_v = 1.0 / (vb_all * g_all)
    t_move = np.concatenate([[0.0], np.cumsum(np.diff(s_all) * 0.5 * (inv_v[:-1] + inv_v[1:]))])
    ip = np.searchsorted(s_all, s_p)
    s_k = np.insert(s_all, ip + 1, s_all[ip])
    t_k = np.insert(t_move, ip + 1, t_move[ip])
    shift = np.zeros_like(t_k)
    dup = ip + 1 + np.arange(n_p)
    np.add.at(shift, dup, dwell)
    t_k = t_k + np.cumsum(shift)
    pause_start = t_k[dup - 1] if n_p else np.zeros(0)
    duration = float(t_k[-1])
    rate = float(rng.uniform(*params.rate_range_hz))
    n = math.floor(duration * rate + 1e-9) + 1
    t = np.arange(n) / rate if n >= 2 else np.array([0.0, duration])
    s_n = np.interp(t, t_k, s_k)
    xy = np.stack([np.interp(s_n, s_v, p[:, 0]), np.interp(s_n, s_v, p[:, 1])], axis=1)
    if n_p and params.sway_amplitude_m > 0:
        for t0, d in zip(pause_start, dwell, strict=True):
            sel = (t > t0) & (t < t0 + d)
            if not sel.any():
                continue
            tau = t[sel] - t0
            a = params.sway_amplitude_m * rng.uniform(0.5, 1.0)
            f = rng.uniform(0.2, 0.8, 2)
            phi = rng.uniform(0.0, 2 * math.pi, 2)
            taper = np.sin(math.pi * tau / d)
            xy[sel] += a * taper[:, None] * np.sin(2 * math.pi * f[None, :] * tau[:, None] + phi[None, :])
    return Walk(t, xy)
