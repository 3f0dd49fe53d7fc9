"""The simplest rules a person could draw from a walk with a ruler: the yardsticks of every element.

A learned method that loses to one of these on an element is a bug, whatever its loss says:

- :func:`walk_box_method`: the footprint is the walk's bounding box grown by a margin; no doors, no
  furniture;
- :func:`dilated_walk_method`: the footprint is the walk dilated by a radius; a door of the usual
  width on the wall nearest to each end of the walk (people enter and leave through doors); no
  furniture;
- :func:`unvisited_furniture_method`: another method's footprint and doors, with every interior cell
  that the walk did not come near called furniture.

They read the walks whose evidence the room uses (:attr:`~w2m_core.types.PreparedRoom.evidence_walks`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import InvalidInputError
from w2m_core.grid import (
    FOUR_CONNECTED,
    cell_centres_m,
    extract_boundary_loop,
    inverse_distance_map,
    largest_component,
    make_grid,
)
from w2m_core.params import GridParams
from w2m_core.postprocess import clean_door_labels, endpoint_door_labels, loop_labels_to_door_masks
from w2m_core.types import Cell, FloorPlanGrid, Method, MethodResult, PreparedRoom

__all__ = ["dilated_walk_method", "unvisited_furniture_method", "walk_box_method"]


def _walk_points(room: PreparedRoom) -> NDArray[np.float64]:
    return np.concatenate([w.xy_m for w in room.evidence_walks])


def _near_walks(room: PreparedRoom, params: GridParams, radius_m: float) -> NDArray[np.bool_]:
    """(n, n) bool, the cells whose centre lies within ``radius_m`` of one of the room's walks.

    Walk by walk: the end of one walk is not joined to the start of the next.
    """
    near = np.zeros((params.n_cells, params.n_cells), bool)
    for w in room.evidence_walks:
        near |= inverse_distance_map(w.xy_m, params.n_cells, params.cell_size_m, radius_m) > 0
    return near


def _footprint_grid(inside: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The largest 4-connected component of ``inside``, holes filled."""
    mask = largest_component(inside)
    filled: NDArray[np.bool_] = ndimage.binary_fill_holes(mask, structure=FOUR_CONNECTED)
    return filled


def walk_box_method(margin_m: float = 0.4) -> Method:
    """The walk's bounding box grown by ``margin_m`` on every side, as the footprint.

    Parameters
    ----------
    margin_m : how far the walls lie beyond the walk's extremes, metres (>= 0).
    """
    if not margin_m >= 0:
        raise InvalidInputError(f"margin_m={margin_m}; it must be >= 0")

    def method(prepared: Sequence[PreparedRoom], params: GridParams) -> list[MethodResult]:
        centres = cell_centres_m(params.n_cells, params.cell_size_m)
        out: list[MethodResult] = []
        for room in prepared:
            pts = _walk_points(room)
            lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
            inside = np.all((centres >= lo) & (centres <= hi), axis=-1)
            cells = np.where(inside, Cell.IN, Cell.OUT).astype(np.uint8)
            out.append((make_grid(cells, cell_size_m=params.cell_size_m), None))
        return out

    return method


def dilated_walk_method(
    radius_m: float = 0.5, door_width_segments: int = 4, endpoint_radius_m: float = 1.0
) -> Method:
    """The walk dilated by ``radius_m`` as the footprint, and a door through each end of the walk.

    Parameters
    ----------
    radius_m : cells whose centre lies within this distance of the walk are inside, metres.
    door_width_segments : the width of each door, in segments (4 = 1 m on the paper's grid).
    endpoint_radius_m : a walk end puts a door on the nearest straight wall within this distance
        (:func:`w2m_core.postprocess.endpoint_door_labels`), metres.
    """
    if not radius_m > 0 or not endpoint_radius_m > 0 or door_width_segments < 1:
        raise InvalidInputError(
            f"radius_m={radius_m}, endpoint_radius_m={endpoint_radius_m} must be > 0 and "
            f"door_width_segments={door_width_segments} >= 1"
        )

    def method(prepared: Sequence[PreparedRoom], params: GridParams) -> list[MethodResult]:
        out: list[MethodResult] = []
        for room in prepared:
            interior = _footprint_grid(_near_walks(room, params, radius_m))
            cells = np.where(interior, Cell.IN, Cell.OUT).astype(np.uint8)
            if not interior.any():
                out.append((make_grid(cells, cell_size_m=params.cell_size_m), None))
                continue
            loop = extract_boundary_loop(interior, params.cell_size_m)
            ends = np.array([p for w in room.evidence_walks for p in (w.xy_m[0], w.xy_m[-1])])
            labels = endpoint_door_labels(loop, ends, endpoint_radius_m)
            labels = clean_door_labels(labels, loop, door_width_segments)
            door_h, door_v = loop_labels_to_door_masks(labels, loop, params.n_cells)
            out.append((make_grid(cells, door_h, door_v, params.cell_size_m), None))
        return out

    return method


def unvisited_furniture_method(base: Method, visit_radius_m: float = 0.5) -> Method:
    """``base``'s footprint and doors; every interior cell the walk did not come near is furniture.

    Parameters
    ----------
    base : the method whose footprint and doors are kept (its furniture is replaced).
    visit_radius_m : a cell whose centre lies within this distance of a walk was visited, metres
        (0.5 m, the paper's inverse-distance cut-off: the walk's map is positive there).
    """
    if not visit_radius_m > 0:
        raise InvalidInputError(f"visit_radius_m={visit_radius_m}; it must be > 0")

    def method(prepared: Sequence[PreparedRoom], params: GridParams) -> list[MethodResult]:
        out: list[MethodResult] = []
        for room, (grid, _) in zip(prepared, base(prepared, params), strict=True):
            visited = _near_walks(room, params, visit_radius_m)
            interior = grid.interior
            cells = np.where(interior & ~visited, Cell.FURN, np.where(interior, Cell.IN, Cell.OUT))
            out.append(
                (FloorPlanGrid(cells.astype(np.uint8), grid.seg_h, grid.seg_v, grid.cell_size_m), None)
            )
        return out

    return method
