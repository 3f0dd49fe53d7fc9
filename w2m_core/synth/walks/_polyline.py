"""Polyline helpers shared by the route finder and the timing."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]


def dedupe(p: F64, eps: float = 1e-9) -> F64:
    """(k, 2) the polyline ``p`` (m, 2) without the vertices that lie within ``eps`` of the vertex before them."""
    if p.shape[0] < 2:
        return p
    d = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], d > eps])
    return np.asarray(p[keep], dtype=np.float64)
