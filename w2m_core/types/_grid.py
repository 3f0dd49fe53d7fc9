"""The discrete floor-plan grid (paper Sec. 3.1): labels and per-cell probabilities."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types._arrays import readonly_array


class Cell(IntEnum):
    """Cell labels of the DFPG (paper Sec. 3.1)."""

    OUT = 0
    IN = 1
    FURN = 2


class Seg(IntEnum):
    """Segment labels of the DFPG (paper Sec. 3.1)."""

    NONE = 0
    WALL = 1
    DOOR = 2


@dataclass(frozen=True, slots=True, eq=False)
class FloorPlanGrid:
    """A discrete floor-plan grid, DFPG (paper Sec. 3.1).

    Attributes
    ----------
    cells : (n, n) uint8, :class:`Cell` labels.
    seg_h : (n+1, n) uint8, :class:`Seg` labels of horizontal segments.
    seg_v : (n, n+1) uint8, :class:`Seg` labels of vertical segments.
    cell_size_m : side of a cell in metres.
    """

    cells: NDArray[np.uint8]
    seg_h: NDArray[np.uint8]
    seg_v: NDArray[np.uint8]
    cell_size_m: float = 0.25

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells)
        if cells.ndim != 2 or cells.shape[0] != cells.shape[1]:
            raise InvalidInputError(f"cells has shape {cells.shape}, expected a square (n, n)")
        n = cells.shape[0]
        seg_h, seg_v = np.asarray(self.seg_h), np.asarray(self.seg_v)
        if seg_h.shape != (n + 1, n):
            raise InvalidInputError(f"seg_h has shape {seg_h.shape}, expected ({n + 1}, {n})")
        if seg_v.shape != (n, n + 1):
            raise InvalidInputError(f"seg_v has shape {seg_v.shape}, expected ({n}, {n + 1})")
        for name, a, hi in (("cells", cells, 2), ("seg_h", seg_h, 2), ("seg_v", seg_v, 2)):
            if a.size and (a.min() < 0 or a.max() > hi):
                raise InvalidInputError(f"{name} holds labels outside 0..{hi}")
        if not self.cell_size_m > 0:
            raise InvalidInputError(f"cell_size_m={self.cell_size_m}; it must be positive")
        object.__setattr__(self, "cells", readonly_array(cells.astype(np.uint8)))
        object.__setattr__(self, "seg_h", readonly_array(seg_h.astype(np.uint8)))
        object.__setattr__(self, "seg_v", readonly_array(seg_v.astype(np.uint8)))

    @property
    def n_cells(self) -> int:
        """Cells per side."""
        return int(self.cells.shape[0])

    @property
    def interior(self) -> NDArray[np.bool_]:
        """(n, n) bool, the interior map I^in (furniture counted as inside)."""
        return np.asarray(self.cells != Cell.OUT)

    @property
    def free(self) -> NDArray[np.bool_]:
        """(n, n) bool, the free-space map I^free (furniture counted as outside)."""
        return np.asarray(self.cells == Cell.IN)

    @property
    def furniture(self) -> NDArray[np.bool_]:
        """(n, n) bool, furniture cells."""
        return np.asarray(self.cells == Cell.FURN)

    @property
    def door_h(self) -> NDArray[np.bool_]:
        """(n+1, n) bool, horizontal door segments."""
        return np.asarray(self.seg_h == Seg.DOOR)

    @property
    def door_v(self) -> NDArray[np.bool_]:
        """(n, n+1) bool, vertical door segments."""
        return np.asarray(self.seg_v == Seg.DOOR)


@dataclass(frozen=True, slots=True, eq=False)
class CellConfidence:
    """Per-cell and per-segment probabilities on a plan's grid.

    Attributes
    ----------
    interior_prob : (n, n) float32 in [0, 1], probability that a cell is inside the room.
    furniture_prob : (n, n) float32 in [0, 1], probability that a cell holds furniture.
    door_prob_h : (n+1, n) float32 in [0, 1], probability that a horizontal segment is a door.
    door_prob_v : (n, n+1) float32 in [0, 1], probability that a vertical segment is a door.
    """

    interior_prob: NDArray[np.float32]
    furniture_prob: NDArray[np.float32]
    door_prob_h: NDArray[np.float32]
    door_prob_v: NDArray[np.float32]

    def __post_init__(self) -> None:
        n = np.asarray(self.interior_prob).shape[0]
        shapes = {
            "interior_prob": (n, n),
            "furniture_prob": (n, n),
            "door_prob_h": (n + 1, n),
            "door_prob_v": (n, n + 1),
        }
        for name, shape in shapes.items():
            a = np.asarray(getattr(self, name), dtype=np.float32)
            if a.shape != shape:
                raise InvalidInputError(f"{name} has shape {a.shape}, expected {shape}")
            if not np.all(np.isfinite(a)) or a.min(initial=0.0) < 0 or a.max(initial=0.0) > 1:
                raise InvalidInputError(f"{name} must hold probabilities in [0, 1]")
            object.__setattr__(self, name, readonly_array(a))
