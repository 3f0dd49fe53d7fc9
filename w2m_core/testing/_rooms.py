"""Named canonical rooms on the 64 x 64 grid of 0.25 m cells: L, U, furnished with a door."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.grid import make_grid
from w2m_core.types import Cell, FloorPlanGrid

N = 64
"""Cells per side of the canonical grid."""
C = 0.25
"""Cell size of the canonical grid, metres."""


def rect_cells(i0: int, i1: int, j0: int, j1: int, n: int = N) -> NDArray[np.uint8]:
    """Cells with rows i0..i1-1 and columns j0..j1-1 inside."""
    c = np.zeros((n, n), dtype=np.uint8)
    c[i0:i1, j0:j1] = Cell.IN
    return c


def l_room(n: int = N) -> FloorPlanGrid:
    """An L-shaped room: a 5 x 3 m block plus a 2 x 2 m arm above its left end; no doors."""
    c = rect_cells(20, 32, 20, 40, n)
    c[32:40, 20:28] = Cell.IN
    return make_grid(c)


def u_room(n: int = N) -> FloorPlanGrid:
    """A U-shaped room: a 6 x 2 m base and two 2 x 3 m arms."""
    c = rect_cells(20, 28, 20, 44, n)
    c[28:40, 20:28] = Cell.IN
    c[28:40, 36:44] = Cell.IN
    return make_grid(c)


def furnished_room(n: int = N) -> FloorPlanGrid:
    """A 4 x 3 m room (rows 24..35, cols 24..39) with a 1 x 1 m block and a 1 m door in its bottom wall."""
    c = rect_cells(24, 36, 24, 40, n)
    c[28:32, 30:34] = Cell.FURN
    door_h = np.zeros((n + 1, n), dtype=bool)
    door_h[24, 26:30] = True
    return make_grid(c, door_h=door_h)
