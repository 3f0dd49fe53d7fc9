"""Binary morphology on cell masks for the heuristic baseline: squares, closing, opening, hulls, bumps."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.grid import FOUR_CONNECTED


def _square(half_width_cells: int) -> NDArray[np.bool_]:
    return np.ones((2 * half_width_cells + 1, 2 * half_width_cells + 1), dtype=bool)


def _dilate(mask: NDArray[np.bool_], half_width_cells: int) -> NDArray[np.bool_]:
    if half_width_cells <= 0:
        return mask.copy()
    return np.asarray(ndimage.binary_dilation(mask, structure=_square(half_width_cells)))


def _close(mask: NDArray[np.bool_], structure: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Binary closing that treats the outside of the grid as empty (no erosion from the border)."""
    p = structure.shape[0]
    padded = np.pad(mask, p)
    closed = ndimage.binary_closing(padded, structure=structure)
    return np.asarray(closed[p:-p, p:-p])


def _open(mask: NDArray[np.bool_], structure: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Binary opening, the outside of the grid empty."""
    p = structure.shape[0]
    opened = ndimage.binary_opening(np.pad(mask, p), structure=structure)
    return np.asarray(opened[p:-p, p:-p])


def _fill(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    return np.asarray(ndimage.binary_fill_holes(mask, structure=FOUR_CONNECTED))


def _orthogonal_hull(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The orthogonally convex hull: rows and columns filled between their first and last set cell, iterated."""
    a = mask.copy()
    for _ in range(8):
        left = np.maximum.accumulate(a, axis=1)
        right = np.maximum.accumulate(a[:, ::-1], axis=1)[:, ::-1]
        down = np.maximum.accumulate(a, axis=0)
        up = np.maximum.accumulate(a[::-1], axis=0)[::-1]
        b = a | (left & right) | (down & up)
        if np.array_equal(a, b):
            break
        a = b
    return a


def _runs_along_rows(a: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Maximal runs of True in each row: (row, start, stop), stop exclusive."""
    d = np.diff(np.pad(a.astype(np.int8), ((0, 0), (1, 1))), axis=1)
    rows, starts = np.nonzero(d == 1)
    _, stops = np.nonzero(d == -1)
    return rows, starts, stops


def _remove_bumps_below(a: NDArray[np.bool_], max_width_cells: int) -> NDArray[np.bool_]:
    """Remove one-cell-deep bumps that stick out downwards (towards row -1) from a straight wall.

    A bump is a horizontal run of set cells in row ``i`` whose cells all have an empty cell below
    and a set cell above, bounded left and right by empty cells in row ``i`` and by set cells in
    row ``i + 1`` (the wall continues flush on both sides). ``a`` is padded, so no bump touches the
    array edge.
    """
    below = np.zeros_like(a)
    below[1:] = a[:-1]
    above = np.zeros_like(a)
    above[:-1] = a[1:]
    candidate = a & ~below & above
    rows, starts, stops = _runs_along_rows(candidate)
    if rows.size == 0:
        return a
    w = a.shape[1]
    ok = (stops - starts <= max_width_cells) & (starts >= 1) & (stops < w) & (rows + 1 < a.shape[0])
    rows, starts, stops = rows[ok], starts[ok], stops[ok]
    ok = ~a[rows, starts - 1] & ~a[rows, stops] & a[rows + 1, starts - 1] & a[rows + 1, stops]
    out = a.copy()
    for i, j0, j1 in zip(rows[ok], starts[ok], stops[ok], strict=True):
        out[i, j0:j1] = False
    return out


def _remove_bumps_and_dents(mask: NDArray[np.bool_], max_width_cells: int) -> NDArray[np.bool_]:
    """One-cell-deep bumps and dents (up to ``max_width_cells`` wide) on straight walls, removed."""
    if max_width_cells <= 0:
        return mask
    a = np.pad(mask, 2)
    for invert in (False, True):
        b = ~a if invert else a
        for k in range(4):
            r = np.ascontiguousarray(np.rot90(b, k))
            r = _remove_bumps_below(r, max_width_cells)
            b = np.ascontiguousarray(np.rot90(r, -k))
        a = ~b if invert else b
    return np.asarray(a[2:-2, 2:-2])
