"""Summary numbers of a room grid: area, bounding box, doors, furniture."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from w2m_core.grid import FOUR_CONNECTED
from w2m_core.synth.rooms._masks import runs
from w2m_core.types import FloorPlanGrid

__all__ = ["RoomStats", "room_stats"]


@dataclass(frozen=True, slots=True)
class RoomStats:
    """Summary numbers of one room.

    Attributes
    ----------
    area_m2 : floor area of the interior (furniture included), m2.
    width_m, height_m : sides of the interior's axis-aligned bounding box, metres.
    diagonal_m : diagonal of that bounding box, metres.
    n_doors : number of doors (maximal straight runs of door segments).
    furniture_fraction : furniture cells / interior cells (0 for an empty interior).
    n_furniture_regions : 4-connected components of furniture cells.
    """

    area_m2: float
    width_m: float
    height_m: float
    diagonal_m: float
    n_doors: int
    furniture_fraction: float
    n_furniture_regions: int


def room_stats(grid: FloorPlanGrid) -> RoomStats:
    """Area, bounding-box diagonal, door count and furniture fraction of a room grid.

    Examples
    --------
    >>> import numpy as np
    >>> from w2m_core.grid import make_grid
    >>> cells = np.zeros((20, 20), np.uint8); cells[2:14, 2:18] = 1   # 3 m x 4 m
    >>> s = room_stats(make_grid(cells))
    >>> s.area_m2, round(s.diagonal_m, 3), s.n_doors
    (12.0, 5.0, 0)
    """
    c = grid.cell_size_m
    interior = grid.interior
    n_int = int(interior.sum())
    if n_int == 0:
        return RoomStats(0.0, 0.0, 0.0, 0.0, 0, 0.0, 0)
    rows = np.flatnonzero(interior.any(axis=1))
    cols = np.flatnonzero(interior.any(axis=0))
    h_m = float(rows[-1] - rows[0] + 1) * c
    w_m = float(cols[-1] - cols[0] + 1) * c
    n_doors = int(runs(grid.door_h)[0].size + runs(grid.door_v.T)[0].size)
    furn = grid.furniture
    _, n_regions = ndimage.label(furn, structure=FOUR_CONNECTED)
    return RoomStats(
        area_m2=n_int * c * c,
        width_m=w_m,
        height_m=h_m,
        diagonal_m=math.hypot(w_m, h_m),
        n_doors=n_doors,
        furniture_fraction=float(furn.sum()) / n_int,
        n_furniture_regions=int(n_regions),
    )
