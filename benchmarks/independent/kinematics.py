"""From a planned path to a 10 Hz walk: smoothing, speed profile, pauses, gait sway.

Choices (this generator's own):

* each leg is simplified (Douglas-Peucker, 7 cm) to drop the grid staircase, then the whole path is
  resampled every 5 cm and smoothed with a Gaussian of 0.3 m along the path, piece by piece between
  the pauses, which stay where they were planned (less smoothing, down to none, when the smoothed
  path would come closer than 0.12 m to a wall or a piece of furniture);
* cruising speed drawn uniformly in 0.8-1.4 m/s, times a slowly varying factor (random walk
  over ~3 m, sd 8 %, within 0.75-1.25), slowed in turns to keep the sideways acceleration under
  1 m/s^2 (``v <= sqrt(1 / curvature)``) and ramped down to standstill (1 m/s^2) at every pause
  and at the ends on the free floor (the walker passes a door at walking speed);
* a lateral sway of the phone at stride frequency (0.8-1.0 Hz), 0-3 cm amplitude, vanishing
  at standstill; the ends of the walk stay exact;
* samples every 0.1 s from t = 0 to the end (the timeline is stretched by < 0.1 s to end on one).
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from scipy import ndimage
from shapely.geometry import LineString

from .grid import FloorGrid

STEP_M = 0.05
DT_S = 0.1
SMOOTHING_M: tuple[float, ...] = (0.3, 0.2, 0.1, 0.0)
MIN_CLEARANCE_M = 0.12
DECEL_MPS2 = 1.0
LATERAL_MPS2 = 1.0


def _resample(legs: list[np.ndarray], pauses: list[float]) -> tuple[np.ndarray, list[tuple[int, float]]]:
    """Simplify the legs, join them, resample every 5 cm; pauses as (sample index, seconds)."""
    chunks: list[np.ndarray] = []
    joints_m: list[float] = []
    total_m = 0.0
    for leg in legs:
        pts = np.asarray(LineString(leg).simplify(0.07).coords) if len(leg) > 1 else leg
        if chunks:  # consecutive legs share their joint
            pts = np.vstack([chunks[-1][-1:], pts[1:]])
        total_m += float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else 0.0
        chunks.append(pts if not chunks else pts[1:])
        joints_m.append(total_m)
    poly = np.vstack(chunks)
    keep = np.concatenate([[True], np.hypot(*np.diff(poly, axis=0).T) > 1e-9])
    poly = poly[keep]
    s_m = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poly, axis=0).T))])
    n = max(int(np.ceil(s_m[-1] / STEP_M)), 2)
    s_new = np.linspace(0.0, s_m[-1], n + 1)
    xy_m = np.column_stack([np.interp(s_new, s_m, poly[:, 0]), np.interp(s_new, s_m, poly[:, 1])])
    ds_m = s_m[-1] / n
    marks = [
        (round(j / ds_m) if ds_m > 0 else 0, p) for j, p in zip(joints_m[:-1], pauses, strict=True) if p > 0
    ]
    return xy_m, marks


def _gauss(xy_m: np.ndarray, sigma_m: float) -> np.ndarray:
    """Gaussian smoothing along the path with point-reflected ends (the ends do not move)."""
    if sigma_m <= 0 or len(xy_m) < 3:
        return xy_m.copy()
    sigma = sigma_m / STEP_M
    pad = min(int(4 * sigma), len(xy_m) - 1)
    head = 2 * xy_m[0] - xy_m[1 : pad + 1][::-1]
    tail = 2 * xy_m[-1] - xy_m[-pad - 1 : -1][::-1]
    padded = np.vstack([head, xy_m, tail])
    smooth = ndimage.gaussian_filter1d(padded, sigma, axis=0, mode="nearest")
    out = np.asarray(smooth[pad : pad + len(xy_m)], dtype=float)
    out[0], out[-1] = xy_m[0], xy_m[-1]
    return out


def _safe(xy_m: np.ndarray, grid: FloorGrid, exempt: np.ndarray) -> bool:
    """Whether every non-exempt point keeps ``MIN_CLEARANCE_M`` (or lies in a door corridor)."""
    rows, cols = grid.cell_of(xy_m)
    ok = (grid.clearance_m[rows, cols] >= MIN_CLEARANCE_M) | (grid.corridor & grid.free)[rows, cols]
    return bool(np.all(ok | exempt))


def smooth_path(
    legs: list[np.ndarray], pauses: list[float], grid: FloorGrid, door_ends: tuple[bool, bool]
) -> tuple[np.ndarray, list[tuple[int, float]]]:
    """Resampled, smoothed path and its pauses.

    Parameters
    ----------
    legs, pauses : list
        From :func:`planner.plan_path`.
    grid : FloorGrid
        The walkable grid (for the clearance test).
    door_ends : (bool, bool)
        Whether the start / end lies at a door (the last 0.6 m there are exempt from the test).

    Returns
    -------
    (numpy.ndarray, list of (int, float))
        ``(n, 2)`` points 5 cm apart (metres) and (sample index, pause seconds) pairs.
    """
    xy_m, marks = _resample(legs, pauses)
    exempt = np.zeros(len(xy_m), dtype=bool)
    n_end = int(0.6 / STEP_M)
    if door_ends[0]:
        exempt[:n_end] = True
    if door_ends[1]:
        exempt[-n_end:] = True
    cuts = sorted({0, len(xy_m) - 1, *(min(max(i, 0), len(xy_m) - 1) for i, _ in marks)})
    for sigma_m in SMOOTHING_M:
        out = xy_m.copy()
        for a, b in pairwise(cuts):
            out[a : b + 1] = _gauss(xy_m[a : b + 1], sigma_m)
        if _safe(out, grid, exempt):
            return out, marks
    return xy_m, marks


def _ou(rng: np.random.Generator, n: int, corr: float, sd: float) -> np.ndarray:
    """Stationary AR(1) series of length ``n`` with lag-one correlation ``corr``."""
    out = np.empty(n)
    out[0] = rng.normal(0.0, sd)
    shocks = rng.normal(0.0, sd * np.sqrt(1.0 - corr**2), size=n)
    for i in range(1, n):
        out[i] = corr * out[i - 1] + shocks[i]
    return out


def timed_walk(
    rng: np.random.Generator,
    xy_m: np.ndarray,
    marks: list[tuple[int, float]],
    door_ends: tuple[bool, bool] = (False, False),
) -> tuple[np.ndarray, np.ndarray, float]:
    """Walk a smoothed path with a human speed profile and sample it at 10 Hz.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    xy_m : numpy.ndarray
        ``(n, 2)`` path points 5 cm apart, metres.
    marks : list of (int, float)
        Pauses as (sample index, seconds).
    door_ends : (bool, bool)
        Whether the start / end is at a door: the walker passes a door at walking speed, while
        an end on the free floor starts / ends at standstill.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, float)
        ``t_s`` (from 0, step 0.1 s), ``(m, 2)`` positions in metres, and the cruising speed (m/s).
    """
    n = len(xy_m)
    cruise_mps = float(rng.uniform(0.8, 1.4))
    seg_m = np.hypot(*np.diff(xy_m, axis=0).T)
    s_m = np.concatenate([[0.0], np.cumsum(seg_m)])
    heading = np.unwrap(np.arctan2(*np.diff(xy_m, axis=0).T[::-1]))
    turn = np.abs(np.gradient(heading)) / np.maximum(seg_m, 1e-6)
    curvature = ndimage.gaussian_filter1d(np.concatenate([turn, turn[-1:]]), 0.3 / STEP_M)
    factor = np.clip(1.0 + _ou(rng, n, np.exp(-STEP_M / 3.0), 0.08), 0.75, 1.25)
    stops = np.array(
        ([] if door_ends[0] else [0]) + [i for i, _ in marks] + ([] if door_ends[1] else [n - 1]),
        dtype=int,
    )
    to_stop_m = np.min(np.abs(s_m[:, None] - s_m[stops][None, :]), axis=1, initial=np.inf)
    v_mps = np.minimum(cruise_mps * factor, np.sqrt(LATERAL_MPS2 / np.maximum(curvature, 1e-6)))
    v_mps = np.maximum(np.minimum(v_mps, np.sqrt(2 * DECEL_MPS2 * to_stop_m)), 0.08)
    dt_s = seg_m / (0.5 * (v_mps[1:] + v_mps[:-1]))
    t_knot = np.concatenate([[0.0], np.cumsum(dt_s)])
    s_knot = s_m.copy()
    for idx, pause_s in sorted(marks, reverse=True):
        idx = min(max(idx, 0), n - 1)
        t_knot = np.concatenate([t_knot[: idx + 1], t_knot[idx:] + pause_s])
        s_knot = np.concatenate([s_knot[: idx + 1], s_knot[idx:]])
    total_s = t_knot[-1]
    n_steps = max(int(np.ceil(total_s / DT_S - 1e-9)), 1)
    t_knot = t_knot * (n_steps * DT_S / total_s)
    t_s = np.arange(n_steps + 1) * DT_S
    s_t = np.interp(t_s, t_knot, s_knot)
    out = np.column_stack([np.interp(s_t, s_m, xy_m[:, 0]), np.interp(s_t, s_m, xy_m[:, 1])])
    # lateral sway, proportional to the speed, zero at standstill and at the ends
    v_t = np.gradient(s_t, t_s)
    h_t = np.interp(s_t, s_m[:-1] + 0.5 * seg_m, heading)
    normal = np.column_stack([-np.sin(h_t), np.cos(h_t)])
    amp_m = rng.uniform(0.0, 0.03)
    phase = 2 * np.pi * rng.uniform(0.8, 1.0) * t_s + rng.uniform(0, 2 * np.pi)
    ramp = np.clip(np.minimum(s_t, s_m[-1] - s_t) / 0.5, 0.0, 1.0)
    sway_m = amp_m * np.sin(phase) * np.clip(v_t / cruise_mps, 0.0, 1.0) * ramp
    out += normal * sway_m[:, None]
    out[0], out[-1] = xy_m[0], xy_m[-1]
    return t_s, out, cruise_mps
