"""Doors and furniture for a footprint: the labelled grid of one room."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import FOUR_CONNECTED, make_grid
from w2m_core.synth.rooms._doors import longest_wall_cells, place_doors
from w2m_core.synth.rooms._furniture import furnish_crop
from w2m_core.synth.rooms._masks import pad1
from w2m_core.synth.rooms._params import BoolArray, Cells, FamilyParams, RoomFamily, RoomGenParams
from w2m_core.types import Cell, FloorPlanGrid

__all__ = ["furnish_footprint"]


def _check_interior(interior: NDArray[np.bool_]) -> BoolArray:
    """The mask as bool, checked: square, not empty, one 4-connected component."""
    m = np.asarray(interior)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise InvalidInputError(f"interior has shape {m.shape}, expected a square (n, n)")
    m = m.astype(bool)
    if not m.any():
        raise EmptyGeometryError("the interior mask is empty; a room needs at least one interior cell")
    _, n = ndimage.label(m, structure=FOUR_CONNECTED)
    if n != 1:
        raise InvalidInputError(
            f"the interior mask has {n} 4-connected components; furnish one room at a time"
        )
    return m


def furnish(
    interior: BoolArray,
    rng: np.random.Generator,
    params: RoomGenParams,
    fam: FamilyParams,
    cells: Cells,
    tries: int,
) -> FloorPlanGrid | None:
    """Doors and furniture for a full-grid interior mask, or None after ``tries`` failed draws."""
    n = interior.shape[0]
    rows = np.flatnonzero(interior.any(axis=1))
    cols = np.flatnonzero(interior.any(axis=0))
    r0, c0 = int(rows[0]), int(cols[0])
    p = pad1(interior[r0 : rows[-1] + 1, c0 : cols[-1] + 1])
    for _ in range(tries):
        doors = place_doors(rng, p, fam, cells)
        if doors is None:
            continue
        door_h_c, door_v_c, clear = doors
        furn = furnish_crop(rng, p, clear, fam, cells, params.max_furniture_attempts)
        if furn is None:
            continue
        hc, wc = p.shape[0] - 2, p.shape[1] - 2
        cell_labels = np.zeros((n, n), dtype=np.uint8)
        core = p[1:-1, 1:-1].astype(np.uint8) * np.uint8(Cell.IN)
        core[furn[1:-1, 1:-1]] = Cell.FURN
        cell_labels[r0 : r0 + hc, c0 : c0 + wc] = core
        door_h = np.zeros((n + 1, n), dtype=bool)
        door_v = np.zeros((n, n + 1), dtype=bool)
        hi, hj = np.nonzero(door_h_c)
        door_h[hi - 1 + r0, hj - 1 + c0] = True
        vi, vj = np.nonzero(door_v_c)
        door_v[vi - 1 + r0, vj - 1 + c0] = True
        return make_grid(cell_labels, door_h, door_v, cell_size_m=cells.cell_size_m)
    return None


def furnish_footprint(
    interior: NDArray[np.bool_],
    rng: np.random.Generator,
    params: RoomGenParams = RoomGenParams(),
    family: RoomFamily = "complex",
    cell_size_m: float = 0.25,
) -> FloorPlanGrid:
    """Doors and furniture for a given footprint, with the generator's rules.

    Parameters
    ----------
    interior : (n, n) bool, the footprint's cells (one 4-connected component).
    rng : random generator (all draws come from it).
    params : generator parameters; door widths, clearances and the family's door count and
        furniture knobs are used.
    family : whose door-count and furniture knobs to use.
    cell_size_m : side of a cell, metres.

    Returns
    -------
    FloorPlanGrid with cells IN / FURN inside the footprint, walls on its boundary and doors on them.

    Raises
    ------
    InvalidInputError
        If the mask is not square or not one component, if no wall is long enough for a door
        (door width plus twice the corner gap), or if no furniture layout in the family's range was
        found after ``params.max_retries`` draws.
    EmptyGeometryError
        If the mask is empty.
    """
    m = _check_interior(interior)
    fam = params.family_params(family)
    cells = Cells.of(params, cell_size_m)
    need = cells.door_min + 2 * cells.corner_gap
    longest = longest_wall_cells(m)
    if longest < need:
        raise InvalidInputError(
            f"the footprint's longest straight wall is {longest} cells ({longest * cell_size_m:.2f} m); a door "
            f"needs {need} cells ({need * cell_size_m:.2f} m: the door and a corner gap on each side)"
        )
    grid = furnish(m, rng, params, fam, cells, params.max_retries)
    if grid is None:
        lo, hi = fam.furniture_fraction_range
        raise InvalidInputError(
            f"no furniture layout covering {lo:.0%} to {hi:.0%} of this {int(m.sum())}-cell footprint was found "
            f"in {params.max_retries} tries; widen furniture_fraction_range or pass a larger footprint"
        )
    return grid
