"""The heuristic baseline as a planning method, for rooms of one or several walks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.baseline._heuristic import heuristic_plan_grid
from w2m_core.errors import InvalidInputError
from w2m_core.grid import FOUR_CONNECTED, largest_component, make_grid, wall_masks
from w2m_core.params import GridParams
from w2m_core.types import Cell, FloorPlanGrid, MethodResult, PreparedRoom, Seg

BASELINE_VERSION = "heuristic-1"
"""The model version of plans made by :func:`heuristic_method`."""


def heuristic_method(prepared: Sequence[PreparedRoom], params: GridParams) -> list[MethodResult]:
    """The non-learned baseline as a method (no probabilities).

    A room with several walks is planned walk by walk and the plans merged
    (:func:`merge_heuristic_grids`).
    """
    out: list[MethodResult] = []
    for p in prepared:
        grids = [heuristic_plan_grid(w.xy_m, params) for w in p.evidence_walks]
        out.append((grids[0] if len(grids) == 1 else merge_heuristic_grids(grids), None))
    return out


def merge_heuristic_grids(grids: Sequence[FloorPlanGrid], snap_m: float = 1.0) -> FloorPlanGrid:
    """Merge the heuristic's plans of several walks of one room (all on one grid).

    - footprint: the union of the footprints (largest 4-connected component, holes filled);
    - furniture: cells of the footprint that every plan covering them calls furniture (a walk that
      came through a cell shows it free);
    - doors: the door segments of every plan, each moved outward along its wall's normal onto the
      merged footprint's boundary (at most ``snap_m``; further, it is dropped; the heuristic puts
      doors where a walk touches the wall, and the union's wall there may come from another walk);
      a segment is a door where at least half of the plans (rounded up) put one, so a wall that a
      single walk of four happened to touch does not become a door.

    Merging a plan with itself gives the plan back.

    Parameters
    ----------
    grids : one plan per walk, same grid size and cell size.
    snap_m : how far a door may move out onto the merged boundary, metres.

    Raises
    ------
    InvalidInputError
        If no grid is given or their sizes differ.
    """
    if not grids:
        raise InvalidInputError("no plan given to merge")
    n, c = grids[0].n_cells, grids[0].cell_size_m
    if any(g.n_cells != n or g.cell_size_m != c for g in grids):
        raise InvalidInputError("the plans to merge lie on different grids; plan every walk on one grid")
    covered = np.sum([g.interior for g in grids], axis=0)
    interior = largest_component(covered > 0)
    if not interior.any():
        return grids[0]
    interior = ndimage.binary_fill_holes(interior, structure=FOUR_CONNECTED)
    furn_votes = np.sum([g.cells == Cell.FURN for g in grids], axis=0)
    furniture = interior & (covered > 0) & (furn_votes == covered)
    cells = np.where(furniture, Cell.FURN, np.where(interior, Cell.IN, Cell.OUT)).astype(np.uint8)
    wall_h, wall_v = wall_masks(interior)
    votes_h, votes_v = np.zeros(wall_h.shape, np.int64), np.zeros(wall_v.shape, np.int64)
    steps = round(snap_m / c)
    for g in grids:
        door_h, door_v = np.zeros_like(wall_h), np.zeros_like(wall_v)
        inside = np.pad(g.interior, 1)  # cell (i, j) at [i + 1, j + 1]; outside the grid is out
        for i, j in np.argwhere(g.seg_h == Seg.DOOR):
            out = 1 if inside[i, j + 1] else -1  # the cell below h[i, j] is inside: outward is up
            _snap(door_h, wall_h, i, j, out, 0, steps)
        for i, j in np.argwhere(g.seg_v == Seg.DOOR):
            out = 1 if inside[i + 1, j] else -1  # the cell left of v[i, j] is inside: outward is right
            _snap(door_v, wall_v, i, j, 0, out, steps)
        votes_h += door_h
        votes_v += door_v
    need = (len(grids) + 1) // 2
    return make_grid(cells, votes_h >= need, votes_v >= need, c)


def _snap(
    door: NDArray[np.bool_], wall: NDArray[np.bool_], i: int, j: int, di: int, dj: int, steps: int
) -> None:
    """Mark the first wall segment from (i, j) outward by (di, dj), within ``steps``, as a door."""
    for k in range(steps + 1):
        ii, jj = i + k * di, j + k * dj
        if not (0 <= ii < wall.shape[0] and 0 <= jj < wall.shape[1]):
            return
        if wall[ii, jj]:
            door[ii, jj] = True
            return
