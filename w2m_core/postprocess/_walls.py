"""Walls where the walk says they are: a wall run just beyond a walk's end is moved onto that end.

People enter and leave a room through its doors, so a walk's first and last samples lie on or just
inside a door, and so on a wall. A footprint network that puts the wall a few tenths of a metre
beyond the walk's end puts the door there too, further than the paper's 0.25 m tolerance from the
true one. :func:`snap_walls_to_points` moves such a straight wall run inward onto the end, for the
whole run (a straight wall is one line), unless the walk itself was beyond the new wall.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.postprocess._footprint import close_wall_loop

__all__ = ["snap_walls_to_points"]

# (row step, column step) of the four directions a wall can lie in from a point: up, down, right, left
_DIRECTIONS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def _depth(interior: NDArray[np.bool_], i: int, j: int, di: int, dj: int) -> int:
    """Interior cells from cell (i, j) (excluded) to the boundary in direction (di, dj)."""
    n = interior.shape[0]
    k = 0
    while (
        0 <= i + (k + 1) * di < n
        and 0 <= j + (k + 1) * dj < n
        and interior[i + (k + 1) * di, j + (k + 1) * dj]
    ):
        k += 1
    return k


def _run(interior: NDArray[np.bool_], i: int, j: int, di: int, dj: int, depth: int) -> list[int]:
    """The cross positions of the straight wall run ``depth`` cells beyond (i, j) in (di, dj).

    Columns for up / down, rows for left / right: contiguous, inside, at the same depth.
    """
    n = interior.shape[0]
    along = (0, 1) if di != 0 else (1, 0)
    out = [j if di != 0 else i]
    for sign in (-1, 1):
        k = 1
        while True:
            ii, jj = i + sign * k * along[0], j + sign * k * along[1]
            if not (0 <= ii < n and 0 <= jj < n) or not interior[ii, jj]:
                break
            if _depth(interior, ii, jj, di, dj) != depth:
                break
            out.append(jj if di != 0 else ii)
            k += 1
    return sorted(out)


def snap_walls_to_points(
    interior: NDArray[np.bool_],
    points_m: NDArray[np.floating],
    walk_cells: NDArray[np.bool_],
    cell_size_m: float,
    max_shift_m: float = 0.75,
) -> NDArray[np.bool_]:
    """Move the nearest straight wall run beyond each point inward onto the point's cell.

    Parameters
    ----------
    interior : (n, n) bool, the footprint (4-connected, holes filled).
    points_m : (p, 2) grid-frame metres: the walk ends.
    walk_cells : (n, n) bool, the cells the walks passed through; a run is not moved over them.
    cell_size_m : side of a cell, metres.
    max_shift_m : the farthest a wall is moved, metres; a wall further from the point than this is
        left (the walk did not end at it). Walls right at the point's cell (depth 0) stay too.

    Returns
    -------
    (n, n) bool: the footprint with the moved runs' cells outside, closed into one wall loop
    (:func:`w2m_core.postprocess.close_wall_loop`: largest component, holes filled, no diagonal
    pinch). The input when no run moves.

    Raises
    ------
    InvalidInputError
        If the shapes differ or ``max_shift_m`` is negative.
    """
    if interior.shape != walk_cells.shape or interior.ndim != 2:
        raise InvalidInputError(
            f"interior {interior.shape} and walk_cells {walk_cells.shape} must be one (n, n)"
        )
    if not max_shift_m >= 0:
        raise InvalidInputError(f"max_shift_m={max_shift_m}; it must be >= 0")
    out = np.array(interior, dtype=bool)
    n = out.shape[0]
    max_cells = int(np.floor(max_shift_m / cell_size_m + 1e-9))
    for x, y in np.asarray(points_m, np.float64).reshape(-1, 2):
        i, j = int(np.floor(y / cell_size_m)), int(np.floor(x / cell_size_m))
        if not (0 <= i < n and 0 <= j < n) or not out[i, j]:
            continue
        depths = [(_depth(out, i, j, di, dj), di, dj) for di, dj in _DIRECTIONS]
        depth, di, dj = min(depths)
        if not 0 < depth <= max_cells:
            continue
        cut = np.zeros_like(out)
        for c in _run(out, i, j, di, dj, depth):
            ii, jj = (i, c) if di != 0 else (c, j)
            for k in range(1, depth + 1):
                cut[ii + k * di if di != 0 else ii, jj + k * dj if dj != 0 else jj] = True
        if (cut & walk_cells).any():
            continue
        out &= ~cut
    if np.array_equal(out, interior) or not out.any():
        return np.array(interior, dtype=bool)
    return close_wall_loop(out)  # a cut may leave a diagonal pinch: one closed wall loop again
