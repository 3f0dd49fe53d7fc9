"""Typed, validated containers shared by every stage.

Conventions
-----------
*Grid frame.* A floor-plan grid of ``n x n`` cells of side ``c`` metres covers ``[0, n c] x [0, n c]``
with x to the right and y up. Cell ``(i, j)`` (row ``i``, column ``j``) covers
``x in [j c, (j+1) c]``, ``y in [i c, (i+1) c]``. Horizontal segment ``h[i, j]`` (array shape
``(n+1, n)``) lies on ``y = i c`` from ``x = j c`` to ``(j+1) c``, between cells ``(i-1, j)`` below and
``(i, j)`` above. Vertical segment ``v[i, j]`` (shape ``(n, n+1)``) lies on ``x = j c`` from
``y = i c`` to ``(i+1) c``, between cells ``(i, j-1)`` on the left and ``(i, j)`` on the right.

*Walk frame.* The frame a walk was recorded in (metres, any origin, any rotation). A
:class:`GridTransform` maps walk-frame points into the grid frame and back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, MultiPolygon, Polygon

from w2m_core.errors import InvalidInputError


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


def readonly_array(a: NDArray[Any]) -> NDArray[Any]:
    """A read-only copy of an array (for the arrays of frozen containers)."""
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True, eq=False)
class Walk:
    """A timed planar trajectory.

    Attributes
    ----------
    t_s : (n,) float64, seconds, strictly increasing.
    xy_m : (n, 2) float64, metres in the walk's own frame.
    """

    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=np.float64)
        xy = np.asarray(self.xy_m, dtype=np.float64)
        if t.ndim != 1:
            raise InvalidInputError(f"t_s has shape {t.shape}, expected (n,)")
        if xy.shape != (t.shape[0], 2):
            raise InvalidInputError(f"xy_m has shape {xy.shape}, expected ({t.shape[0]}, 2)")
        if t.shape[0] < 2:
            raise InvalidInputError(f"a walk needs at least two samples, got {t.shape[0]}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
            raise InvalidInputError("walk contains NaN or inf; drop or interpolate those samples")
        dt = np.diff(t)
        if np.any(dt <= 0):
            k = int(np.argmax(dt <= 0))
            raise InvalidInputError(
                f"t_s is not strictly increasing at sample {k + 1} ({t[k + 1]:.3f} after {t[k]:.3f}); "
                "sort the samples or merge duplicates"
            )
        object.__setattr__(self, "t_s", readonly_array(t))
        object.__setattr__(self, "xy_m", readonly_array(xy))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t_s.shape[0])

    @property
    def length_m(self) -> float:
        """Path length in metres."""
        return float(np.sum(np.linalg.norm(np.diff(self.xy_m, axis=0), axis=1)))

    @property
    def duration_s(self) -> float:
        """Duration in seconds."""
        return float(self.t_s[-1] - self.t_s[0])


@dataclass(frozen=True, slots=True)
class GridTransform:
    """A rigid map from a walk frame to a grid frame.

    ``p_grid = R(rotation_rad) @ (p_walk - pivot_walk_m) + pivot_grid_m``.

    Attributes
    ----------
    rotation_rad : rotation applied to walk-frame vectors, radians, counter-clockwise.
    pivot_walk_m : (x, y) metres in the walk frame that maps to ``pivot_grid_m``.
    pivot_grid_m : (x, y) metres in the grid frame.
    """

    rotation_rad: float = 0.0
    pivot_walk_m: tuple[float, float] = (0.0, 0.0)
    pivot_grid_m: tuple[float, float] = (0.0, 0.0)

    @property
    def matrix(self) -> NDArray[np.float64]:
        """(3, 3) homogeneous matrix, walk frame to grid frame."""
        c, s = np.cos(self.rotation_rad), np.sin(self.rotation_rad)
        r = np.array([[c, -s], [s, c]])
        t = np.asarray(self.pivot_grid_m) - r @ np.asarray(self.pivot_walk_m)
        m = np.eye(3)
        m[:2, :2] = r
        m[:2, 2] = t
        return m

    def walk_to_grid(self, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (n, 2) walk-frame points to the grid frame."""
        m = self.matrix
        return np.asarray(xy_m, dtype=np.float64) @ m[:2, :2].T + m[:2, 2]

    def grid_to_walk(self, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (n, 2) grid-frame points back to the walk frame."""
        m = self.matrix
        return (np.asarray(xy_m, dtype=np.float64) - m[:2, 2]) @ m[:2, :2]

    def shapely_walk_to_grid(self) -> tuple[float, float, float, float, float, float]:
        """Coefficients for ``shapely.affinity.affine_transform``, walk frame to grid frame."""
        m = self.matrix
        return (m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])

    def shapely_grid_to_walk(self) -> tuple[float, float, float, float, float, float]:
        """Coefficients for ``shapely.affinity.affine_transform``, grid frame to walk frame."""
        m = np.linalg.inv(self.matrix)
        return (m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])

    def compose(self, other: GridTransform) -> GridTransform:
        """The transform ``other`` followed by ``self`` (``self.walk_to_grid(other.walk_to_grid(p))``)."""
        rot = self.rotation_rad + other.rotation_rad
        pivot_walk = other.pivot_walk_m
        pivot_grid = tuple(self.walk_to_grid(np.asarray([other.pivot_grid_m]))[0])
        return GridTransform(float(rot), pivot_walk, (float(pivot_grid[0]), float(pivot_grid[1])))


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


@dataclass(frozen=True, slots=True, eq=False)
class Plan:
    """A floor plan of one room, in the frame of its (first) walk.

    Attributes
    ----------
    footprint : the interior space enclosed by the walls, metres, walk frame.
    doors : one straight segment per door, on the footprint boundary.
    furniture : furniture regions inside the footprint.
    footprint_confidence, door_confidences, furniture_confidences : in [0, 1]; one per door and
        one per polygon of ``furniture`` (in ``furniture.geoms`` order).
    grid : the labelled grid the plan was vectorised from (grid frame).
    transform : walk frame to grid frame of ``grid``.
    confidence : per-cell probabilities on ``grid``, when the method provides them.
    model_version : which method and weights produced the plan.
    n_walks : how many walks went in.
    walks_grid : the input walks in the grid frame (for drawing and diagnostics).
    extra : JSON-serialisable properties carried into the plan file.
    """

    footprint: Polygon
    doors: tuple[LineString, ...]
    furniture: MultiPolygon
    footprint_confidence: float
    door_confidences: tuple[float, ...]
    furniture_confidences: tuple[float, ...]
    grid: FloorPlanGrid
    transform: GridTransform
    model_version: str
    n_walks: int = 1
    confidence: CellConfidence | None = None
    walks_grid: tuple[Walk, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.door_confidences) != len(self.doors):
            raise InvalidInputError(
                f"{len(self.doors)} doors but {len(self.door_confidences)} door confidences"
            )
        if len(self.furniture_confidences) != len(self.furniture.geoms):
            raise InvalidInputError(
                f"{len(self.furniture.geoms)} furniture polygons but "
                f"{len(self.furniture_confidences)} furniture confidences"
            )
        confs = (self.footprint_confidence, *self.door_confidences, *self.furniture_confidences)
        if any(not 0.0 <= c <= 1.0 for c in confs):
            raise InvalidInputError("confidences must lie in [0, 1]")
        if self.n_walks < 1:
            raise InvalidInputError(f"n_walks={self.n_walks}; a plan needs at least one walk")

    @property
    def cell_size_m(self) -> float:
        """Cell size of the plan's grid, metres."""
        return self.grid.cell_size_m
