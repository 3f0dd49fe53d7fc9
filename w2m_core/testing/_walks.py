"""Named canonical walks: a straight walk, a rectangle loop, a walk with a NaN, unsorted time."""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from w2m_core.types import Walk


def straight_walk(length_m: float = 20.0, speed_mps: float = 1.0, rate_hz: float = 10.0) -> Walk:
    """A straight walk along +x, starting at the origin."""
    t = np.arange(0.0, length_m / speed_mps + 1e-9, 1.0 / rate_hz)
    return Walk(t, np.c_[t * speed_mps, np.zeros_like(t)])


def rectangle_loop(w_m: float = 4.0, h_m: float = 3.0, step_m: float = 0.05) -> Walk:
    """A closed counter-clockwise loop around a w x h rectangle with its corner at the origin."""
    corners = np.array([[0, 0], [w_m, 0], [w_m, h_m], [0, h_m], [0, 0]], dtype=float)
    pts = [corners[0]]
    for a, b in itertools.pairwise(corners):
        k = int(np.ceil(np.linalg.norm(b - a) / step_m))
        pts.extend(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
    xy = np.asarray(pts, dtype=np.float64)
    return Walk(np.arange(len(xy), dtype=np.float64) * 0.05, xy)


def walk_with_nan() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arrays of a walk whose third sample is NaN."""
    t = np.arange(5, dtype=float)
    xy = np.c_[t, t]
    xy[2, 0] = np.nan
    return t, xy


def unsorted_time() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arrays of a walk whose time goes backwards at sample 3."""
    t = np.array([0.0, 1.0, 2.0, 1.5, 3.0])
    return t, np.c_[t, t]


def moved_walk(walk: Walk, rotation_deg: float, shift_m: tuple[float, float], dt_s: float = 0.0) -> Walk:
    """``walk`` turned by ``rotation_deg`` about the origin, then shifted by ``shift_m``; time + ``dt_s``."""
    t = np.deg2rad(rotation_deg)
    r = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return Walk(walk.t_s + dt_s, walk.xy_m @ r.T + np.asarray(shift_m, dtype=np.float64))
