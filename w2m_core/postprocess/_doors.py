"""Door post-processing on the wall-boundary loop: drop isolated nodes, normalise widths to 1 m.

A door prediction is one label per node of a :class:`~w2m_core.grid.BoundaryLoop` (a node is a unit
wall segment), in loop order.

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 6, "Postprocessing of raw predictions".
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import HORIZONTAL, BoundaryLoop
from w2m_core.types import FloorPlanGrid, Seg

# A door interval on the loop: (first loop index, number of segments), running in loop order.
_Interval = tuple[int, int]


def _door_labels(is_door: NDArray[np.generic], m: int, threshold: float) -> NDArray[np.bool_]:
    a = np.asarray(is_door)
    if a.shape != (m,):
        raise InvalidInputError(f"is_door has shape {a.shape}, expected ({m},): one label per loop segment")
    if a.dtype == np.bool_:
        return a.copy()
    if not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
        raise InvalidInputError("is_door must be bool labels or finite door probabilities")
    return np.asarray(a >= threshold)


def drop_isolated_doors(is_door: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Relabel as wall every door node whose previous and next loop nodes are both walls.

    Parameters
    ----------
    is_door : (m,) bool, door labels in loop order (the loop is cyclic).

    Returns
    -------
    (m,) bool.

    Examples
    --------
    >>> import numpy as np
    >>> drop_isolated_doors(np.array([1, 0, 0, 1, 1, 0, 0], bool)).astype(int).tolist()
    [0, 0, 0, 1, 1, 0, 0]
    """
    d = np.asarray(is_door, dtype=bool)
    if d.size == 0:
        return d.copy()
    return np.asarray(d & (np.roll(d, 1) | np.roll(d, -1)))


def _straight_runs(
    loop: BoundaryLoop,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Maximal straight runs of the loop (no corner inside).

    Returns
    -------
    run_of : (m,) int64, the run of every segment.
    run_start : (r,) int64, first loop index of each run.
    run_len : (r,) int64, segments in each run.
    """
    m = len(loop)
    corners = np.nonzero(loop.is_corner_after)[0]
    if corners.size == 0:  # not a closed rectilinear loop; treat it as one straight run
        return np.zeros(m, dtype=np.int64), np.zeros(1, dtype=np.int64), np.array([m], dtype=np.int64)
    starts = np.sort((corners + 1) % m).astype(np.int64)
    lengths = (np.roll(starts, -1) - starts) % m
    lengths[lengths == 0] = m  # a single corner: one run round the whole loop
    run_of = (np.searchsorted(starts, np.arange(m), side="right") - 1) % len(starts)
    return run_of.astype(np.int64), starts, lengths.astype(np.int64)


def endpoint_door_labels(
    loop: BoundaryLoop, points_m: NDArray[np.floating], radius_m: float
) -> NDArray[np.bool_]:
    """Door labels on the wall nearest to each point (the ends of a walk: people enter through doors).

    For each point, the nearest wall segment within ``radius_m`` (by its midpoint) that lies on a
    straight run of at least two segments is labelled a door together with its neighbour on that run,
    so that :func:`clean_door_labels` keeps it and grows it to a whole door there (a segment alone on
    a corner step would be dropped as isolated, or as a one-segment run).

    Parameters
    ----------
    loop : the wall loop.
    points_m : (p, 2) float, metres, grid frame.
    radius_m : the farthest a labelled segment's midpoint may be from its point, metres.

    Returns
    -------
    (m,) bool, in loop order; ``False`` everywhere when no segment qualifies.
    """
    m = len(loop)
    out = np.zeros(m, dtype=bool)
    if m == 0:
        return out
    run_of, _, run_len = _straight_runs(loop)
    mid = (np.asarray(loop.start_m, np.float64) + np.asarray(loop.end_m, np.float64)) / 2
    for pt in np.asarray(points_m, np.float64).reshape(-1, 2):
        d = np.linalg.norm(mid - pt, axis=1)
        for k in np.argsort(d, kind="stable").tolist():
            if d[k] > radius_m:
                break
            if run_len[run_of[k]] < 2:
                continue
            nxt, prv = (k + 1) % m, (k - 1) % m
            out[k] = True
            out[nxt if run_of[nxt] == run_of[k] else prv] = True
            break
    return out


def _cyclic_runs(d: NDArray[np.bool_]) -> list[_Interval]:
    """Maximal runs of True on a cycle, as (start, length)."""
    m = d.shape[0]
    if not d.any():
        return []
    if d.all():
        return [(0, m)]
    f = int(np.argmin(d))  # a False index: no run wraps past it
    r = np.roll(d, -f).astype(np.int8)
    diff = np.diff(np.concatenate([[0], r, [0]]))
    starts, stops = np.nonzero(diff == 1)[0], np.nonzero(diff == -1)[0]
    return [((int(s) + f) % m, int(e - s)) for s, e in zip(starts, stops, strict=True)]


def _normalise(
    span: _Interval,
    run_of: NDArray[np.int64],
    run_start: NDArray[np.int64],
    run_len: NDArray[np.int64],
    width: int,
) -> _Interval | None:
    """The normalised door for a run of door nodes, or None when it cannot be placed."""
    m = run_of.shape[0]
    start, length = span
    nodes = (start + np.arange(length)) % m
    ids = run_of[nodes]
    # The straight run holding most of the door's nodes; ties: the longer run, then the first met.
    best = max(dict.fromkeys(ids.tolist()), key=lambda r: (int(np.sum(ids == r)), int(run_len[r])))
    big_r, big_s = int(run_start[best]), int(run_len[best])
    pos = (nodes[ids == best] - big_r) % m
    w = min(width, big_s)
    if w < min(2, width):
        return None  # a 1-segment straight run cannot hold a door of 2 or more segments
    centre = (int(pos.min()) + int(pos.max()) + 1) / 2.0
    a = math.floor(centre - w / 2.0 + 0.5)  # half-way cases go to the later position
    a = min(max(a, 0), big_s - w)
    return ((big_r + a) % m, w)


def _union(p: _Interval, q: _Interval, m: int) -> _Interval:
    """The cyclic span covering two overlapping or touching intervals."""
    (sp, lp), (sq, lq) = p, q
    o = (sq - sp) % m
    if o <= lp:
        return (sp, min(m, max(lp, o + lq)))
    return (sq, min(m, max(lq, (sp - sq) % m + lp)))


def _first_conflict(doors: list[_Interval], m: int) -> tuple[int, int] | None:
    """Two doors that overlap or touch (no wall segment between them), or None."""
    owner = np.full(m, -1, dtype=np.int64)
    for k, (s, n) in enumerate(doors):
        idx = (s + np.arange(n)) % m
        taken = owner[idx]
        if np.any(taken >= 0):
            return int(taken[taken >= 0][0]), k
        owner[idx] = k
    nxt = np.roll(owner, -1)
    clash = np.nonzero((owner >= 0) & (nxt >= 0) & (owner != nxt))[0]
    if clash.size:
        k = int(clash[0])
        return int(owner[k]), int(nxt[k])
    return None


def clean_door_labels(
    is_door: NDArray[np.generic], loop: BoundaryLoop, width_segments: int = 4, threshold: float = 0.5
) -> NDArray[np.bool_]:
    """Clean predicted door labels on a wall loop (paper Sec. 6).

    Rules, in order:

    1. Probabilities are thresholded (``>= threshold`` is a door); bool labels are taken as they are.
    2. Isolated door nodes (previous and next loop nodes both walls) become walls.
    3. Every maximal run of door nodes becomes one door of exactly ``width_segments`` segments
       (default 4 = 1 m) on a single straight wall run, never across a corner:

       - the straight run is the one holding most of the door's nodes (ties: the longer straight
         run, then the first one met in loop order);
       - the door is centred on the centre of the door nodes on that straight run (when exact centring
         is impossible, half a segment off, it goes half a segment later in loop order) and shifted,
         if needed, to lie inside the straight run (a door near a corner slides away from it);
       - if the straight run is shorter than ``width_segments``, the door takes the whole straight
         run; if that is a single segment (and ``width_segments >= 2``), the door is dropped, as a
         one-segment door would be an isolated node.
    4. Doors that overlap or touch (no wall segment between them) are merged: the cyclic span of
       both is normalised again as in 3. Repeated until every two doors are at least one wall
       segment apart.

    Parameters
    ----------
    is_door : (m,) bool door labels, or float door probabilities, in loop order.
    loop : the wall loop the labels belong to, ``len(loop) == m``.
    width_segments : door width in segments (>= 1).
    threshold : door probability threshold, used for float input only.

    Returns
    -------
    (m,) bool, cleaned door labels in loop order.
    """
    m = len(loop)
    if width_segments < 1:
        raise InvalidInputError(f"width_segments={width_segments}; it must be at least 1")
    d = drop_isolated_doors(_door_labels(is_door, m, threshold))
    run_of, run_start, run_len = _straight_runs(loop)
    doors = [
        door
        for span in _cyclic_runs(d)
        if (door := _normalise(span, run_of, run_start, run_len, width_segments)) is not None
    ]
    while (pair := _first_conflict(doors, m)) is not None:
        i, j = pair
        merged = _normalise(_union(doors[i], doors[j], m), run_of, run_start, run_len, width_segments)
        doors = [x for k, x in enumerate(doors) if k not in (i, j)]
        if merged is not None:
            doors.append(merged)
    out = np.zeros(m, dtype=bool)
    for s, n in doors:
        out[(s + np.arange(n)) % m] = True
    return out


def _check_loop_fits(loop: BoundaryLoop, n_cells: int) -> None:
    if len(loop) == 0:
        return
    horizontal = loop.orientation == HORIZONTAL
    hi = np.where(horizontal[:, None], [n_cells, n_cells - 1], [n_cells - 1, n_cells])
    if np.any(loop.index < 0) or np.any(loop.index > hi):
        raise InvalidInputError(f"the loop has segments outside a {n_cells} x {n_cells} grid")


def loop_labels_to_door_masks(
    is_door: NDArray[np.bool_], loop: BoundaryLoop, n_cells: int
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """DFPG door masks from door labels in loop order.

    Parameters
    ----------
    is_door : (m,) bool, door labels in loop order, ``len(loop) == m``.
    loop : the wall loop.
    n_cells : cells per side of the grid.

    Returns
    -------
    door_h : (n+1, n) bool, horizontal door segments.
    door_v : (n, n+1) bool, vertical door segments.
    """
    d = _door_labels(is_door, len(loop), 0.5)
    _check_loop_fits(loop, n_cells)
    door_h = np.zeros((n_cells + 1, n_cells), dtype=bool)
    door_v = np.zeros((n_cells, n_cells + 1), dtype=bool)
    horizontal = loop.orientation == HORIZONTAL
    h, v = loop.index[d & horizontal], loop.index[d & ~horizontal]
    door_h[h[:, 0], h[:, 1]] = True
    door_v[v[:, 0], v[:, 1]] = True
    return door_h, door_v


def door_masks_to_loop_labels(grid: FloorPlanGrid, loop: BoundaryLoop) -> NDArray[np.bool_]:
    """Door labels in loop order, read from a grid's segment labels.

    Parameters
    ----------
    grid : the floor-plan grid.
    loop : a wall loop on that grid (e.g. ``extract_boundary_loop(grid.interior)``).

    Returns
    -------
    (m,) bool, True where the loop segment is labelled :attr:`~w2m_core.types.Seg.DOOR`.
    """
    _check_loop_fits(loop, grid.n_cells)
    i, j = loop.index[:, 0], loop.index[:, 1]
    horizontal = loop.orientation == HORIZONTAL
    # Index both arrays at every position; (0, 0) stands in where the other orientation applies.
    on_h = grid.seg_h[np.where(horizontal, i, 0), np.where(horizontal, j, 0)] == Seg.DOOR
    on_v = grid.seg_v[np.where(horizontal, 0, i), np.where(horizontal, 0, j)] == Seg.DOOR
    return np.asarray(np.where(horizontal, on_h, on_v), dtype=bool)
