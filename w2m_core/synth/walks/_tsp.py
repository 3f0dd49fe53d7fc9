"""Travelling salesman order of the tour's points: nearest neighbour, then 2-opt, with fixed ends."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]


def tsp_order(d: F64, start: int, end: int | None) -> list[int]:
    """An open tour over all nodes of the (k, k) distance matrix ``d`` from ``start``.

    ``end`` fixes the last node (it may equal ``start`` for a closed tour); ``None`` leaves it free.
    Nearest neighbour, then 2-opt segment reversals until no move shortens the tour.
    """
    k = d.shape[0]
    big = np.where(np.isfinite(d), d, 1e9)
    # extended matrix: node k is the end (a copy of ``end``, or a free end at zero distance)
    e = np.zeros((k + 1, k + 1))
    e[:k, :k] = big
    if end is not None:
        e[:k, k] = big[:, end]
        e[k, :k] = big[end, :]
        e[k, k] = 0.0
    middle = [x for x in range(k) if x != start and x != end]
    seq = [start]
    left = list(middle)
    while left:
        row = e[seq[-1], left]
        nxt = left.pop(int(np.argmin(row)))
        seq.append(nxt)
    seq.append(k)
    s = np.asarray(seq, dtype=np.intp)
    m = s.size
    if m >= 4:
        ii = np.arange(1, m - 1)
        for _ in range(20 * m):
            i, j = ii[:, None], ii[None, :]
            delta = e[s[i - 1], s[j]] + e[s[i], s[j + 1]] - e[s[i - 1], s[i]] - e[s[j], s[j + 1]]
            delta = np.where(j > i, delta, 0.0)
            flat = int(np.argmin(delta))
            if delta.flat[flat] > -1e-9:
                break
            a, b = divmod(flat, delta.shape[1])
            a, b = a + 1, b + 1
            s[a : b + 1] = s[a : b + 1][::-1]
    out = [int(x) for x in s[:-1]]
    if end is not None:
        out.append(end)
    return out
