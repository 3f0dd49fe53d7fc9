"""What the heuristic baseline reads from a walk: visited cells, tips, door candidates."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.baseline._morphology import _square
from w2m_core.baseline._params import HeuristicParams
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import BoundaryLoop
from w2m_core.params import GridParams

# ------------------------------------------------------------------------------------------- walk


def _validate_walk(xy: NDArray[np.float64], grid: GridParams) -> None:
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InvalidInputError(f"walk_xy_grid_m has shape {xy.shape}, expected (k, 2)")
    if xy.shape[0] < 2:
        raise InvalidInputError(f"a walk needs at least two points, got {xy.shape[0]}")
    if not np.all(np.isfinite(xy)):
        raise InvalidInputError("walk_xy_grid_m contains NaN or inf; drop or interpolate those samples")
    length_m = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    if length_m < grid.cell_size_m:
        raise InvalidInputError(
            f"the walk is {length_m:.3f} m long, shorter than one cell ({grid.cell_size_m} m); "
            "a plan needs a walk through the room"
        )
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    if np.any(lo < 0) or np.any(hi > grid.size_m):
        raise WalkTooLargeError(
            f"the walk spans x in [{lo[0]:.2f}, {hi[0]:.2f}] m, y in [{lo[1]:.2f}, {hi[1]:.2f}] m, outside "
            f"the grid [0, {grid.size_m:.2f}] m; align it first (w2m_core.grid.align_walk)"
        )


def visited_cells(
    points_m: NDArray[np.float64], n_cells: int, cell_size_m: float, radius_m: float
) -> NDArray[np.bool_]:
    """Cells whose centre lies within ``radius_m`` of any of the given points.

    Parameters
    ----------
    points_m : (p, 2) grid-frame metres (a densely resampled walk).
    n_cells : cells per side.   cell_size_m : metres.   radius_m : metres.

    Returns
    -------
    (n, n) bool.

    Examples
    --------
    >>> import numpy as np
    >>> int(visited_cells(np.array([[1.0, 1.0]]), 8, 0.25, 0.2).sum())  # the 4 cells around a corner
    4
    """
    c = cell_size_m
    h = int(np.ceil(radius_m / c + 0.5))
    base = np.floor(points_m / c).astype(np.int64)  # (p, 2) column, row of the containing cell
    off = np.arange(-h, h + 1)
    dj, di = np.meshgrid(off, off, indexing="xy")
    cols = base[:, 0, None] + dj.ravel()[None, :]
    rows = base[:, 1, None] + di.ravel()[None, :]
    dx = (cols + 0.5) * c - points_m[:, 0, None]
    dy = (rows + 0.5) * c - points_m[:, 1, None]
    hit = (dx * dx + dy * dy <= radius_m * radius_m) & (cols >= 0) & (cols < n_cells)
    hit &= (rows >= 0) & (rows < n_cells)
    out = np.zeros((n_cells, n_cells), dtype=bool)
    out[rows[hit], cols[hit]] = True
    return out


def _headings(pts: NDArray[np.float64], w: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Incoming and outgoing displacement (p, 2) of every point over ``w`` resampled steps."""
    i = np.arange(pts.shape[0])
    last = pts.shape[0] - 1
    return pts - pts[np.maximum(i - w, 0)], pts[np.minimum(i + w, last)] - pts


def _cosine(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise cosine between (q, 2) vectors; 0 where either is zero."""
    nu = np.linalg.norm(u, axis=1)
    nv = np.linalg.norm(v, axis=1)
    den = nu * nv
    return np.where(den > 0, np.einsum("qk,qk->q", u, v) / np.maximum(den, 1e-24), 0.0)


def _touch_points(
    pts: NDArray[np.float64], params: HeuristicParams
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(p,) the resampled points on touch stretches, and (p,) the tips (walk ends and turn-backs)."""
    p = pts.shape[0]
    w = max(1, round(params.door_heading_window_m / params.resample_step_m))
    inc, outg = _headings(pts, w)
    tips = _cosine(inc, outg) <= -params.reversal_cos
    tips[0] = tips[-1] = True
    r = round(params.wall_touch_m / params.resample_step_m)
    if r == 0:
        return np.zeros(p, dtype=bool), tips
    spread = np.convolve(tips.astype(np.int64), np.ones(2 * r + 1, dtype=np.int64), mode="same")
    return np.asarray(spread > 0), tips


# ------------------------------------------------------------------------------------------- doors


def _point_segment_distance(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Distances (q, m) from points (q, 2) to segments a->b (m, 2), and the projection parameter."""
    ab = b - a
    ap = p[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("qmk,mk->qm", ap, ab) / np.einsum("mk,mk->m", ab, ab)[None, :], 0.0, 1.0)
    d = ap - t[..., None] * ab[None, :, :]
    return np.sqrt(np.einsum("qmk,qmk->qm", d, d)), t


def _door_candidates(
    pts: NDArray[np.float64],
    interior: NDArray[np.bool_],
    loop: BoundaryLoop,
    c: float,
    params: HeuristicParams,
) -> list[tuple[int, float]]:
    """Door candidates as (loop segment index, projection parameter along it), in priority order."""
    n = interior.shape[0]
    reach = max(params.door_trigger_m, params.door_endpoint_max_m)
    near = ~ndimage.binary_erosion(
        np.pad(interior, 1), structure=_square(int(np.ceil(reach / c)) + 1), border_value=0
    )[1:-1, 1:-1]
    cell = np.clip(np.floor(pts / c).astype(np.int64), 0, n - 1)
    keep = near[cell[:, 1], cell[:, 0]]
    keep[0] = keep[-1] = True
    idx = np.nonzero(keep)[0]
    dist, t = _point_segment_distance(pts[idx], loop.start_m, loop.end_m)
    nearest = np.argmin(dist, axis=1)
    d_min = dist[np.arange(idx.size), nearest]
    t_min = t[np.arange(idx.size), nearest]

    out: list[tuple[int, float]] = []
    for k in (0, idx.size - 1):
        if d_min[k] <= params.door_endpoint_max_m:
            out.append((int(nearest[k]), float(t_min[k])))

    # Mid-walk: close to the boundary and heading outward (in) or inward (out).
    w = max(1, round(params.door_heading_window_m / params.resample_step_m))
    inc, outg = _headings(pts, w)
    direction = loop.direction[nearest]
    normal_out = np.c_[-direction[:, 1], direction[:, 0]]  # interior lies on the right of travel
    trig = (d_min <= params.door_trigger_m) & (
        (_cosine(inc[idx], normal_out) >= params.door_heading_cos)
        | (_cosine(outg[idx], normal_out) <= -params.door_heading_cos)
    )
    hits = np.nonzero(trig)[0]
    if hits.size:
        breaks = np.nonzero(np.diff(idx[hits]) > w)[0] + 1
        events = []
        for group in np.split(hits, breaks):
            best = group[int(np.argmin(d_min[group]))]
            events.append((float(d_min[best]), int(nearest[best]), float(t_min[best])))
        out.extend((k, tt) for _, k, tt in sorted(events))
    return out


def _door_window(loop: BoundaryLoop, k: int, t: float, n_segments: int) -> NDArray[np.int64]:
    """Loop indices of ``n_segments`` consecutive segments of the straight run holding segment ``k``.

    Centred at arc position ``t`` of segment ``k`` (0 at its start, 1 at its end), shifted to stay
    in the run; the whole run when it is shorter.
    """
    m = len(loop)
    corner = np.asarray(loop.is_corner_after)
    f0 = (int(np.argmax(corner)) + 1) % m  # the loop position where a run starts
    rolled_corner = np.roll(corner, -f0)
    run_id = np.concatenate([[0], np.cumsum(rolled_corner[:-1])])
    q = (k - f0) % m
    members = np.nonzero(run_id == run_id[q])[0]
    a, length = int(members[0]), int(members.size)
    u = (q - a) + t
    size = min(n_segments, length)
    start = int(np.clip(np.round(u - size / 2.0), 0, length - size))
    return np.asarray((np.arange(a + start, a + start + size) + f0) % m, dtype=np.int64)
