"""A random room of a family, placed in the grid: footprint, doors and furniture."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from shapely.geometry import Polygon

from w2m_core.errors import InvalidInputError
from w2m_core.params import GridParams
from w2m_core.synth.rooms._doors import longest_wall_cells
from w2m_core.synth.rooms._furnish import furnish
from w2m_core.synth.rooms._params import ROOM_SHAPES, Cells, RoomFamily, RoomGenParams, RoomShape
from w2m_core.synth.rooms._real import draw_real_mask
from w2m_core.synth.rooms._shapes import draw_int, draw_synthetic_mask
from w2m_core.types import FloorPlanGrid

__all__ = ["generate_room"]


def generate_room(
    rng: np.random.Generator,
    family: RoomFamily = "complex",
    grid: GridParams = GridParams(),
    params: RoomGenParams = RoomGenParams(),
    footprints: Sequence[Polygon] | None = None,
    *,
    shape: RoomShape | None = None,
) -> FloorPlanGrid:
    """A random single room with doors and furniture, placed at a random position in the grid.

    Parameters
    ----------
    rng : random generator; the same generator state gives the same room.
    family : "simple" (LIFULL-like), "complex" (Matterport-like) or "real" (a footprint from
        ``footprints``, turned by a random multiple of 90 degrees and mirrored as ``params`` says).
    grid : the grid (cells per side, cell size, margin).
    params : generator parameters.
    footprints : polygons in metres (any position, axis-aligned; see
        :func:`w2m_core.synth.real_footprints.load_ilc_footprints`); required for "real".
    shape : force one of :data:`ROOM_SHAPES` for a synthetic family (the box is enlarged if needed).

    Returns
    -------
    FloorPlanGrid of ``grid.n_cells`` cells per side with ``grid.cell_size_m`` cells.

    Raises
    ------
    InvalidInputError
        For an unknown family or shape, "real" without footprints, a grid too small for rooms with
        the margin, or when no valid room was drawn in ``params.max_retries`` tries (for "real":
        when no footprint fits the grid).
    """
    fam = params.family_params(family)
    if shape is not None and shape not in ROOM_SHAPES:
        raise InvalidInputError(f"shape={shape!r}; use one of {ROOM_SHAPES}")
    n, c = grid.n_cells, grid.cell_size_m
    margin = max(grid.margin_cells, params.margin_cells)
    max_side = n - 2 * margin
    cells = Cells.of(params, c)
    if max_side < max(cells.min_side, cells.door_min + 2 * cells.corner_gap):
        raise InvalidInputError(f"a {n}-cell grid with a margin of {margin} cells leaves no room for a room")
    if family == "real" and (footprints is None or len(footprints) == 0):
        raise InvalidInputError(
            "family='real' needs footprints (metric polygons); load them with "
            "w2m_core.synth.real_footprints.load_ilc_footprints()"
        )
    for _ in range(params.max_retries):
        if family == "real":
            assert footprints is not None
            m = draw_real_mask(rng, footprints, params, c, max_side)
        else:
            m = draw_synthetic_mask(rng, fam, cells, max_side, shape)
        if m is None:
            continue
        if longest_wall_cells(m) < cells.door_min + 2 * cells.corner_gap:
            continue
        h, w = m.shape
        i0 = draw_int(rng, margin, n - margin - h)
        j0 = draw_int(rng, margin, n - margin - w)
        interior = np.zeros((n, n), dtype=bool)
        interior[i0 : i0 + h, j0 : j0 + w] = m
        room = furnish(interior, rng, params, fam, cells, tries=3)
        if room is not None:
            return room
    what = "no footprint fits the grid or takes doors and furniture" if family == "real" else "no valid room"
    raise InvalidInputError(
        f"{what} in {params.max_retries} tries (family={family!r}, shape={shape!r}); check the family's size and "
        "furniture knobs against the grid"
    )
