"""Walls where walls are: a footprint's boundary straightened into long, axis-aligned wall runs.

The regularised footprint (:func:`w2m_core.postprocess.regularise_footprint`) is a union of grid cells,
so its boundary is already a rectilinear polygon on the cell corners; what remains are short wall
runs that no room has: one-cell bumps and notches along a wall, and staircases at corners.
:func:`straighten_walls` removes them, greedily and exactly, one edge at a time.

The move
--------
A wall run ``e`` of the polygon (a maximal straight edge) has two neighbours ``a`` (before) and ``b``
(after), both perpendicular to ``e`` and so parallel to each other, ``len(e)`` cells apart. Shifting
``a`` sideways onto the line of ``b`` (or ``b`` onto the line of ``a``) makes ``e`` vanish and ``a`` and
``b`` one run: the cells swept by the shifted edge, a ``len(a) x len(e)`` rectangle, are switched IN
(the edge moves outward) or OUT (inward). A one-cell bump is removed by shifting its outer one-cell
edge onto the wall's line (one cell OUT), a one-cell notch likewise (one cell IN), a staircase step by
shifting one of its one-cell edges onto the next step's line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import HORIZONTAL, extract_boundary_loop
from w2m_core.postprocess._footprint import close_wall_loop

__all__ = ["StraightenParams", "corner_count", "straighten_walls", "wall_runs"]


@dataclass(frozen=True, slots=True)
class StraightenParams:
    """Parameters of :func:`straighten_walls`.

    Attributes
    ----------
    min_run_cells : the shortest wall run (straight edge of the boundary polygon) kept, in cells
        (3 = 0.75 m at 0.25 m cells); shorter runs are removed where a move can remove them.
    max_iterations : the most moves made (each removes at least two corners, so a mask with ``c``
        corners takes at most ``(c - 4) / 2`` moves anyway; this is a second bound).
    """

    min_run_cells: int = 3
    max_iterations: int = 1000

    def __post_init__(self) -> None:
        if not self.min_run_cells >= 1:
            raise InvalidInputError(f"min_run_cells={self.min_run_cells}; it must be an integer >= 1")
        if not self.max_iterations >= 0:
            raise InvalidInputError(f"max_iterations={self.max_iterations}; it must be an integer >= 0")


@dataclass(frozen=True, slots=True)
class _Run:
    """One straight edge of the boundary polygon, on the lattice of cell corners (x = column, y = row).

    ``horizontal`` runs lie on ``y = line`` and span ``x`` in ``[lo, hi]``; vertical ones on ``x = line``.
    """

    horizontal: bool
    line: int
    lo: int
    hi: int

    @property
    def length(self) -> int:
        return self.hi - self.lo


def wall_runs(mask: NDArray[np.bool_]) -> list[tuple[bool, int, int, int]]:
    """The straight edges of the outer boundary polygon of a mask's largest component, in loop order.

    Parameters
    ----------
    mask : (n, n) bool, a footprint (holes are filled, as in :func:`w2m_core.grid.extract_boundary_loop`).

    Returns
    -------
    list of ``(horizontal, line, lo, hi)``, one per edge in clockwise order, lattice units (cells): a
    horizontal edge lies on the row boundary ``y = line`` and spans columns ``lo .. hi`` (length
    ``hi - lo``); a vertical one on the column boundary ``x = line`` and spans rows ``lo .. hi``. The
    number of edges is the number of corners.

    Raises
    ------
    EmptyGeometryError
        If the mask has no IN cell.

    Examples
    --------
    >>> import numpy as np
    >>> m = np.zeros((4, 4), bool); m[1:3, 1:4] = True
    >>> wall_runs(m)
    [(True, 1, 1, 4), (False, 1, 1, 3), (True, 3, 1, 4), (False, 4, 1, 3)]
    """
    return [(r.horizontal, r.line, r.lo, r.hi) for r in _runs(np.asarray(mask, dtype=bool))]


def _runs(mask: NDArray[np.bool_]) -> list[_Run]:
    loop = extract_boundary_loop(mask, cell_size_m=1.0)
    start = np.rint(loop.start_m).astype(np.int64)  # (x, y) lattice points
    end = np.rint(loop.end_m).astype(np.int64)
    firsts = np.flatnonzero(np.roll(loop.is_corner_after, 1))  # segments that begin an edge
    lasts = np.roll(firsts, -1) - 1
    # begin with the edge holding the loop's first segment (the lowest, then leftmost, horizontal one)
    if firsts[0] > 0:  # segment 0 ends the edge that wraps around the loop's start
        firsts, lasts = np.roll(firsts, 1), np.roll(lasts, 1)
    out = []
    for f, last in zip(firsts, lasts, strict=True):
        horizontal = int(loop.orientation[f]) == HORIZONTAL
        p, q = start[f], end[last % len(loop)]
        along, across = (0, 1) if horizontal else (1, 0)
        out.append(
            _Run(horizontal, int(p[across]), int(min(p[along], q[along])), int(max(p[along], q[along])))
        )
    return out


def corner_count(mask: NDArray[np.bool_]) -> int:
    """The number of corners of the boundary of a mask, every 4-component and hole included.

    A lattice point is a corner when its 2 x 2 window of cells holds one or three IN cells, and two
    corners when it holds two diagonal ones (a pinch).

    Parameters
    ----------
    mask : (h, w) bool.

    Returns
    -------
    int, 0 for an empty mask; for a mask that :func:`w2m_core.postprocess.close_wall_loop` leaves
    unchanged, the number of edges of :func:`wall_runs`.

    Examples
    --------
    >>> import numpy as np
    >>> corner_count(np.array([[1, 1, 0], [1, 1, 1]], bool))
    6
    """
    p = np.pad(np.asarray(mask, dtype=bool), 1).astype(np.int8)
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    s = a + b + c + d
    diagonal = (s == 2) & (a == d)
    return int(np.count_nonzero((s == 1) | (s == 3)) + 2 * np.count_nonzero(diagonal))


def _sweep(run: _Run, target: int) -> tuple[slice, slice]:
    """Rows and columns of the cells swept by shifting ``run`` sideways onto the line ``target``."""
    lo, hi = min(run.line, target), max(run.line, target)
    if run.horizontal:  # y = line: rows between the two lines, the run's columns
        return slice(lo, hi), slice(run.lo, run.hi)
    return slice(run.lo, run.hi), slice(lo, hi)


def _moves(mask: NDArray[np.bool_], runs: list[_Run], min_run: int) -> list[tuple[int, int, int, int, int]]:
    """Every move that removes an edge shorter than ``min_run``, in order of preference.

    Each is ``(cells changed, 0 fill / 1 cut, length of the removed edge, index of the shifted edge,
    target line)``; sorted, the fewest changed cells come first, then fills (moving a wall outward)
    before cuts, then shorter removed edges, then the shifted edge's loop order.
    """
    m = len(runs)
    seen: set[tuple[int, int]] = set()
    out = []
    for k, e in enumerate(runs):
        if e.length >= min_run:
            continue
        for a, b in ((k - 1) % m, (k + 1) % m), ((k + 1) % m, (k - 1) % m):
            if (a, runs[b].line) in seen:
                continue
            seen.add((a, runs[b].line))
            shifted, target = runs[a], runs[b].line
            rows, cols = _sweep(shifted, target)
            # The cells beside the shifted edge, on the side it moves to, are all IN or all OUT.
            beside = shifted.line if target > shifted.line else shifted.line - 1
            fill = not bool(mask[beside, shifted.lo] if shifted.horizontal else mask[shifted.lo, beside])
            block = mask[rows, cols]
            changed = int(np.count_nonzero(block != fill))
            out.append((changed, 0 if fill else 1, e.length, a, target))
    out.sort()
    return out


def _validated(
    interior: NDArray[np.generic], keep: NDArray[np.generic] | None
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    a = np.asarray(interior)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"interior has shape {a.shape}, expected a square (n, n)")
    k = np.zeros(a.shape, dtype=bool) if keep is None else np.asarray(keep)
    if k.shape != a.shape:
        raise InvalidInputError(f"keep has shape {k.shape}, expected {a.shape} like interior")
    return a.astype(bool), k.astype(bool)


def straighten_walls(
    interior: NDArray[np.bool_],
    params: StraightenParams = StraightenParams(),
    keep: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """Straighten a footprint's walls: no wall run shorter than ``params.min_run_cells``.

    1. The footprint is ``interior | keep`` closed into one wall loop
       (:func:`w2m_core.postprocess.close_wall_loop`: diagonal gaps bridged, largest 4-component,
       holes filled).
    2. Repeatedly, every move that removes an edge of its boundary polygon shorter than
       ``min_run_cells`` is listed (the edge's neighbour before it shifted onto the line of the
       neighbour after it, or the other way round; module docstring). Of the moves that sweep the
       fewest cells and are *admissible* (after ``close_wall_loop`` of the result the footprint is
       not empty, still holds every ``keep`` cell of step 1's footprint, and has fewer corners than
       before), the one made switches the fewest cells in all, then removes the most corners (a
       one-cell bump goes as a whole, not by widening it), then moves a wall outward rather than
       inward, then removes the shorter edge, then shifts the edge earlier in loop order (the loop
       of :func:`w2m_core.grid.extract_boundary_loop`).
    3. It stops when every edge is at least ``min_run_cells`` long, when no move is admissible, or
       after ``params.max_iterations`` moves.

    Each move removes at least two corners, so there are at most ``(corners - 4) / 2`` of them, each
    costing ``O(n^2)`` per move tried; the result is deterministic. The greedy order is not a global
    optimum: a run shorter than ``min_run_cells`` stays where every move removing it would cut a
    ``keep`` cell or add corners elsewhere (e.g. a room narrower than ``min_run_cells``).

    Parameters
    ----------
    interior : (n, n) bool, a footprint (True = IN), e.g. the cascade's regularised interior.
    params : the shortest run kept and the bound on moves.
    keep : (n, n) bool or None, cells that must stay IN (the cells the walker walked through: a wall
        must not cut through them). They are added to ``interior`` first; those outside its largest
        component after that are not kept (the result is one component).

    Returns
    -------
    (n, n) bool: one 4-connected component without holes or diagonal pinches, whose boundary polygon
    (:func:`wall_runs`) has edges of at least ``min_run_cells`` cells where step 2 could reach it.

    Raises
    ------
    EmptyGeometryError
        If ``interior | keep`` has no IN cell (there are no walls to straighten).
    InvalidInputError
        If the shapes are not one square (n, n).

    Examples
    --------
    >>> import numpy as np
    >>> m = np.zeros((6, 6), bool); m[1:5, 1:5] = True; m[0, 2] = True  # a one-cell bump
    >>> bool((straighten_walls(m) == (np.pad(np.ones((4, 4), bool), 1))).all())
    True
    """
    a, k = _validated(interior, keep)
    start = a | k
    if not start.any():
        raise EmptyGeometryError("the footprint and keep are empty: there are no walls to straighten")
    mask = close_wall_loop(start)
    must = k & mask
    corners = corner_count(mask)
    for _ in range(params.max_iterations):
        best = _best_move(mask, must, corners, params.min_run_cells)
        if best is None:
            break
        mask, corners = best
    return mask


def _best_move(
    mask: NDArray[np.bool_], must: NDArray[np.bool_], corners: int, min_run: int
) -> tuple[NDArray[np.bool_], int] | None:
    """The footprint after the preferred admissible move (see :func:`straighten_walls`), or None."""
    runs = _runs(mask)
    moves = _moves(mask, runs, min_run)
    for swept in sorted({m[0] for m in moves}):
        found: list[tuple[tuple[int, int, int, int, int, int], NDArray[np.bool_]]] = []
        for changed, cut, length, shifted, target in moves:
            if changed != swept:
                continue
            candidate = mask.copy()
            candidate[_sweep(runs[shifted], target)] = not cut
            if not candidate.any():
                continue
            candidate = close_wall_loop(candidate)
            c = corner_count(candidate)
            if c < corners and not (must & ~candidate).any():
                total = int(np.count_nonzero(candidate != mask))
                found.append(((total, c, cut, length, shifted, target), candidate))
        if found:
            key, candidate = min(found, key=lambda f: f[0])
            return candidate, key[1]
    return None
