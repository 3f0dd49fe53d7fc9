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

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.baseline._morphology import (
    _close,
    _dilate,
    _fill,
    _open,
    _orthogonal_hull,
    _remove_bumps_and_dents,
    _square,
)
from w2m_core.baseline._params import HeuristicParams
from w2m_core.baseline._walk_evidence import (
    _door_candidates,
    _door_window,
    _touch_points,
    _validate_walk,
    visited_cells,
)
from w2m_core.errors import InvalidInputError
from w2m_core.grid import (
    FOUR_CONNECTED,
    extract_boundary_loop,
    largest_component,
    make_grid,
    resample_polyline,
)
from w2m_core.params import GridParams
from w2m_core.types import Cell, FloorPlanGrid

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
