"""A non-learned floor plan from a walk: visited cells, morphology and door rules.

This is the yardstick every learned model must beat. It knows nothing about rooms beyond three
habits of people walking in them: they keep some distance from walls, they walk around furniture,
and they enter and leave through doors (where they do touch the wall).

Method
------
1. *Visited cells* ``V``: cells whose centre lies within ``visit_radius_m`` of the walk (the
   walk resampled every ``resample_step_m``). *Tips* are the walk's two ends and its turn-backs
   (cosine between the heading over the last and the next ``door_heading_window_m`` at most
   ``-reversal_cos``); the ``wall_touch_m`` of path around each tip is a *touch* stretch, where
   the walker may be at a wall or in a door. The other points give the *core* visited cells.
2. *Footprint*: the core cells dilated by ``wall_offset_m`` (a square, so the result stays
   axis-aligned), except within ``touch_zone_m`` of a tip where they are dilated by only
   ``touch_wall_offset_m``, united with ``V``; closed with a square of half-width
   ``closing_radius_m`` (bridging gaps between passes), holes filled, the largest 4-connected
   component kept, optionally replaced by its orthogonally convex hull (``orthogonal_hull``);
   then regularised orthogonally: opening and closing with a 3 x 3 square (one-cell spurs, necks
   and notches), removal of one-cell-deep bumps and dents on otherwise straight walls up to
   ``max_bump_width_m`` wide, holes filled and the largest component kept again.
3. *Furniture*: footprint cells that the core cells dilated by ``furniture_offset_m`` (plus ``V``)
   do not reach: pockets the walk goes around and, if ``wall_pockets_as_furniture``, pockets
   along walls (else only the enclosed ones). Pockets are opened with a square of side
   ``furniture_min_width_m`` and kept if their area lies between ``furniture_min_area_m2`` and
   ``min(furniture_max_area_m2, furniture_max_fraction * footprint area)``.
4. *Doors*: where the walk meets the boundary. Candidates are the walk's first and last points when
   they lie within ``door_endpoint_max_m`` of the footprint boundary, and the closest point of every
   stretch where the walk comes within ``door_trigger_m`` of the boundary while heading outward
   (cosine with the outward normal of the nearest boundary segment at least ``door_heading_cos``,
   on the way in or out). Each candidate puts a door of ``door_width_m`` on the straight boundary
   run nearest to it, centred at its projection and shifted to stay inside the run (the whole run
   if it is shorter); candidates whose door would overlap an earlier one are dropped.

Defaults were chosen on training rooms of the synthetic ``complex`` and ``simple`` families (indices
with ``index % 10 < 8``): a 0.5 m wall offset with the orthogonal hull trades a little interior
precision for much better recall than 0.25 m, and the smaller offset near tips keeps doors on the
wall the walker touched.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 3.1 (DFPG), 6 (walk simulation: paths keep one
cell off walls, loop around furniture and connect to doors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import (
    FOUR_CONNECTED,
    BoundaryLoop,
    extract_boundary_loop,
    largest_component,
    make_grid,
    resample_polyline,
)
from w2m_core.params import GridParams
from w2m_core.types import Cell, FloorPlanGrid


@dataclass(frozen=True, slots=True)
class HeuristicParams:
    """Parameters of :func:`heuristic_plan_grid`.

    Attributes
    ----------
    visit_radius_m : a cell is visited when its centre lies within this distance of the walk.
    wall_offset_m : how far people keep off walls; the core visited cells are dilated by this
        much (rounded to whole cells).
    closing_radius_m : half-width of the square used to close the dilated region.
    max_bump_width_m : one-cell-deep bumps and dents on straight walls up to this wide are removed.
    furniture_offset_m : how far people keep off furniture; a pocket is what the walk, dilated by
        this much, does not reach.
    furniture_min_area_m2, furniture_max_area_m2 : area range of a furniture pocket.
    furniture_max_fraction : a pocket larger than this fraction of the footprint is not furniture
        (e.g. the middle of a room walked along its walls).
    furniture_min_width_m : side of the square a furniture pocket is opened with.
    wall_pockets_as_furniture : also count unvisited pockets along walls, not only enclosed ones.
    orthogonal_hull : replace the closed footprint by its orthogonally convex hull (every row and
        column filled between its first and last footprint cell), before regularisation.
    door_width_m : width of every door (rounded to whole cells; 1 m in the paper).
    wall_touch_m : path length at both ends of the walk and around each turn-back that is not
        dilated at all (the walker may be touching a wall or standing in a door there).
    touch_zone_m : within this distance of a tip (walk end or turn-back) the core cells are
        dilated by ``touch_wall_offset_m`` only, so that the wall stays where the walker touched it.
    touch_wall_offset_m : the dilation near tips, metres.
    reversal_cos : a turn-back is where the cosine between the incoming and outgoing heading is
        at most ``-reversal_cos``.
    door_endpoint_max_m : the walk's first / last point makes a door if it lies within this
        distance of the footprint boundary.
    door_trigger_m : a mid-walk door needs the walk within this distance of the boundary.
    door_heading_cos : minimum cosine between the walk's heading and the boundary's outward normal
        for a mid-walk door.
    door_heading_window_m : path length over which the heading is measured, metres.
    resample_step_m : the walk is resampled at this spacing first.
    """

    visit_radius_m: float = 0.2
    wall_offset_m: float = 0.5
    closing_radius_m: float = 0.5
    max_bump_width_m: float = 1.5
    furniture_offset_m: float = 0.25
    furniture_min_area_m2: float = 0.5
    furniture_max_area_m2: float = 6.0
    furniture_max_fraction: float = 0.5
    furniture_min_width_m: float = 0.5
    wall_pockets_as_furniture: bool = True
    orthogonal_hull: bool = True
    door_width_m: float = 1.0
    door_endpoint_max_m: float = 0.5
    wall_touch_m: float = 0.5
    touch_zone_m: float = 1.0
    touch_wall_offset_m: float = 0.25
    reversal_cos: float = 0.8
    door_trigger_m: float = 0.3
    door_heading_cos: float = 0.7
    door_heading_window_m: float = 0.5
    resample_step_m: float = 0.05

    def __post_init__(self) -> None:
        positive = (
            "visit_radius_m",
            "closing_radius_m",
            "door_width_m",
            "door_heading_window_m",
            "resample_step_m",
        )
        for name in positive:
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"{name}={getattr(self, name)}; it must be positive")
        non_negative = (
            "wall_offset_m",
            "max_bump_width_m",
            "furniture_offset_m",
            "furniture_min_area_m2",
            "furniture_max_area_m2",
            "furniture_min_width_m",
            "door_endpoint_max_m",
            "door_trigger_m",
            "wall_touch_m",
            "touch_zone_m",
            "touch_wall_offset_m",
        )
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise InvalidInputError(f"{name}={getattr(self, name)}; it must be >= 0")
        if not 0 <= self.furniture_max_fraction <= 1:
            raise InvalidInputError(f"furniture_max_fraction={self.furniture_max_fraction}; use [0, 1]")
        if not -1 <= self.reversal_cos <= 1:
            raise InvalidInputError(f"reversal_cos={self.reversal_cos}; use [-1, 1]")
        if not -1 <= self.door_heading_cos <= 1:
            raise InvalidInputError(f"door_heading_cos={self.door_heading_cos}; use [-1, 1]")


# -------------------------------------------------------------------------------------- morphology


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


# ------------------------------------------------------------------------------------------- main


def heuristic_plan_grid(
    walk_xy_grid_m: NDArray[np.float64],
    grid: GridParams = GridParams(),
    params: HeuristicParams = HeuristicParams(),
    idm: NDArray[np.float32] | None = None,
) -> FloorPlanGrid:
    """A floor-plan grid from one walk, without learning (see the module docstring for the method).

    Parameters
    ----------
    walk_xy_grid_m : (k, 2) the walk polyline in grid-frame metres (e.g. from
        :func:`w2m_core.grid.align_walk`), k >= 2.
    grid : the grid.
    params : the heuristic's parameters.
    idm : optional (n, n) inverse-distance map of the walk (:func:`w2m_core.grid.walk_idm`, cut-off
        ``grid.idm_cutoff_m``); when given, the visited cells ``V`` are read from it
        (``idm >= 1 - visit_radius_m / idm_cutoff_m``) instead of computed from the polyline (the
        core cells and the tips still come from the polyline).

    Returns
    -------
    FloorPlanGrid : cells OUT / IN / FURN, walls on the footprint boundary, doors of
        ``door_width_m`` on it.

    Raises
    ------
    InvalidInputError
        For a malformed walk (wrong shape, fewer than two points, NaN, shorter than one cell) or
        ``idm`` of the wrong shape or with ``visit_radius_m >= idm_cutoff_m``.
    WalkTooLargeError
        If the walk leaves the grid.
    """
    xy = np.asarray(walk_xy_grid_m, dtype=np.float64)
    _validate_walk(xy, grid)
    n, c = grid.n_cells, grid.cell_size_m
    pts = resample_polyline(xy, params.resample_step_m)

    if idm is None:
        visited = visited_cells(pts, n, c, params.visit_radius_m)
    else:
        m = np.asarray(idm, dtype=np.float64)
        if m.shape != (n, n):
            raise InvalidInputError(f"idm has shape {m.shape}, expected ({n}, {n})")
        if params.visit_radius_m >= grid.idm_cutoff_m:
            raise InvalidInputError(
                f"visit_radius_m={params.visit_radius_m} must be below idm_cutoff_m={grid.idm_cutoff_m} "
                "to read visited cells from the inverse-distance map; pass idm=None"
            )
        visited = m >= 1.0 - params.visit_radius_m / grid.idm_cutoff_m - 1e-6
    if not visited.any():  # pragma: no cover - a walk inside the grid always visits a cell
        raise InvalidInputError("the walk visits no cell of the grid")

    # Footprint.
    k_off = round(params.wall_offset_m / c)
    touch, tips = _touch_points(pts, params)
    core = (
        visited_cells(pts[~touch], n, c, params.visit_radius_m) if (~touch).any() else np.zeros_like(visited)
    )
    zone = visited_cells(pts[tips], n, c, params.touch_zone_m)
    k_near = min(k_off, round(params.touch_wall_offset_m / c))
    reached = _dilate(core, k_near) | (_dilate(core, k_off) & ~zone) | visited
    k_close = max(1, round(params.closing_radius_m / c))
    fp = _close(reached, _square(k_close))
    fp = largest_component(_fill(fp))
    if params.orthogonal_hull:
        fp = _orthogonal_hull(fp)
    sq3 = _square(1)
    fp = _close(_open(fp, sq3), sq3)
    fp = _remove_bumps_and_dents(fp, round(params.max_bump_width_m / c))
    fp = largest_component(_fill(fp))
    if not fp.any():
        # A walk too thin for the 3 x 3 opening (a short straight line): fall back to the dilated walk.
        fp = largest_component(_fill(reached))

    # Furniture.
    reached_furn = _dilate(core, min(k_off, round(params.furniture_offset_m / c))) | visited
    pocket = fp & ~reached_furn
    if not params.wall_pockets_as_furniture:
        pocket &= _fill(reached_furn)
    w_cells = round(params.furniture_min_width_m / c)
    if w_cells > 1:
        pocket = _open(pocket, np.ones((w_cells, w_cells), dtype=bool))
    furniture = np.zeros_like(fp)
    labels, n_lab = ndimage.label(pocket, structure=FOUR_CONNECTED)
    if n_lab:
        area_m2 = np.bincount(labels.ravel())[1:] * c * c
        max_area_m2 = min(params.furniture_max_area_m2, params.furniture_max_fraction * fp.sum() * c * c)
        ok = (area_m2 >= params.furniture_min_area_m2) & (area_m2 <= max_area_m2)
        furniture = np.isin(labels, np.nonzero(ok)[0] + 1)
    cells = np.where(furniture, Cell.FURN, np.where(fp, Cell.IN, Cell.OUT)).astype(np.uint8)

    # Doors.
    loop = extract_boundary_loop(fp, c)
    door_h = np.zeros((n + 1, n), dtype=bool)
    door_v = np.zeros((n, n + 1), dtype=bool)
    taken = np.zeros(len(loop), dtype=bool)
    n_door = max(1, round(params.door_width_m / c))
    for k, t in _door_candidates(pts, fp, loop, c, params):
        window = _door_window(loop, k, t, n_door)
        if taken[window].any():
            continue
        taken[window] = True
    horizontal = taken & (loop.orientation == 0)
    vertical = taken & (loop.orientation == 1)
    door_h[loop.index[horizontal, 0], loop.index[horizontal, 1]] = True
    door_v[loop.index[vertical, 0], loop.index[vertical, 1]] = True
    return make_grid(cells, door_h=door_h, door_v=door_v, cell_size_m=c)
