"""Discrete floor-plan grid (DFPG) construction: walls and doors from cell labels.

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 3.1.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types import Cell, FloorPlanGrid, Seg


def wall_masks(interior: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Segments lying between an interior cell and an outside cell (or the grid border).

    Parameters
    ----------
    interior : (n, n) bool, the interior map I^in.

    Returns
    -------
    wall_h : (n+1, n) bool, horizontal wall segments.
    wall_v : (n, n+1) bool, vertical wall segments.

    Examples
    --------
    >>> import numpy as np
    >>> h, v = wall_masks(np.array([[True, False], [False, False]]))
    >>> h.astype(int).tolist(), v.astype(int).tolist()
    ([[1, 0], [1, 0], [0, 0]], [[1, 1, 0], [0, 0, 0]])
    """
    a = np.asarray(interior, dtype=bool)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"interior has shape {a.shape}, expected a square (n, n)")
    rows = np.pad(a, ((1, 1), (0, 0)))
    cols = np.pad(a, ((0, 0), (1, 1)))
    return rows[:-1] != rows[1:], cols[:, :-1] != cols[:, 1:]


def segments_from_cells(
    cells: NDArray[np.integer],
    door_h: NDArray[np.bool_] | None = None,
    door_v: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """Segment labels (none / wall / door) implied by cell labels and door masks.

    Parameters
    ----------
    cells : (n, n) :class:`~w2m_core.types.Cell` labels.
    door_h : (n+1, n) bool, optional; horizontal segments that are doors. They must be walls.
    door_v : (n, n+1) bool, optional; vertical segments that are doors. They must be walls.

    Returns
    -------
    seg_h : (n+1, n) uint8 :class:`~w2m_core.types.Seg` labels.
    seg_v : (n, n+1) uint8 :class:`~w2m_core.types.Seg` labels.
    """
    c = np.asarray(cells)
    wall_h, wall_v = wall_masks(c != Cell.OUT)
    seg_h = np.where(wall_h, Seg.WALL, Seg.NONE).astype(np.uint8)
    seg_v = np.where(wall_v, Seg.WALL, Seg.NONE).astype(np.uint8)
    for name, door, wall, seg in (("door_h", door_h, wall_h, seg_h), ("door_v", door_v, wall_v, seg_v)):
        if door is None:
            continue
        d = np.asarray(door, dtype=bool)
        if d.shape != wall.shape:
            raise InvalidInputError(f"{name} has shape {d.shape}, expected {wall.shape}")
        off = d & ~wall
        if off.any():
            i, j = np.argwhere(off)[0]
            raise InvalidInputError(
                f"{name}[{i}, {j}] is marked as a door but is not on a wall; doors must lie on the "
                "boundary between interior and outside"
            )
        seg[d] = Seg.DOOR
    return seg_h, seg_v


def make_grid(
    cells: NDArray[np.integer],
    door_h: NDArray[np.bool_] | None = None,
    door_v: NDArray[np.bool_] | None = None,
    cell_size_m: float = 0.25,
) -> FloorPlanGrid:
    """A :class:`~w2m_core.types.FloorPlanGrid` whose walls follow from its cells.

    Parameters
    ----------
    cells : (n, n) cell labels.
    door_h, door_v : optional door masks on wall segments, shapes (n+1, n) and (n, n+1).
    cell_size_m : side of a cell, metres.
    """
    seg_h, seg_v = segments_from_cells(cells, door_h, door_v)
    return FloorPlanGrid(np.asarray(cells, dtype=np.uint8), seg_h, seg_v, cell_size_m)


def empty_grid(n_cells: int = 64, cell_size_m: float = 0.25) -> FloorPlanGrid:
    """A grid with every cell outside and no walls."""
    return make_grid(np.zeros((n_cells, n_cells), dtype=np.uint8), cell_size_m=cell_size_m)


def cell_centres_m(n_cells: int, cell_size_m: float = 0.25) -> NDArray[np.float64]:
    """Grid-frame centres of every cell.

    Returns
    -------
    (n, n, 2) float64, read-only (made once per grid and kept); ``[i, j] = (x, y) =
    ((j + 0.5) c, (i + 0.5) c)``.
    """
    return _cell_centres_m(int(n_cells), float(cell_size_m))


@functools.lru_cache(maxsize=16)
def _cell_centres_m(n_cells: int, cell_size_m: float) -> NDArray[np.float64]:
    k = (np.arange(n_cells) + 0.5) * cell_size_m
    yy, xx = np.meshgrid(k, k, indexing="ij")
    out = np.stack([xx, yy], axis=-1)
    out.flags.writeable = False
    return out


def shift_grid(grid: FloorPlanGrid, di: int, dj: int) -> FloorPlanGrid:
    """Translate a grid by whole cells (rows ``di`` up, columns ``dj`` right).

    Raises
    ------
    InvalidInputError
        If an interior cell would leave the grid.
    """
    n = grid.n_cells
    rows, cols = np.nonzero(grid.cells != Cell.OUT)
    if rows.size and (
        rows.min() + di < 0 or rows.max() + di >= n or cols.min() + dj < 0 or cols.max() + dj >= n
    ):
        raise InvalidInputError(f"shifting by ({di}, {dj}) cells moves the room out of the {n} x {n} grid")

    def move(a: NDArray[np.uint8]) -> NDArray[np.uint8]:
        out = np.zeros_like(a)
        h, w = a.shape
        src = a[max(0, -di) : h - max(0, di), max(0, -dj) : w - max(0, dj)]
        out[max(0, di) : max(0, di) + src.shape[0], max(0, dj) : max(0, dj) + src.shape[1]] = src
        return out

    return FloorPlanGrid(move(grid.cells), move(grid.seg_h), move(grid.seg_v), grid.cell_size_m)


def transform_grid(grid: FloorPlanGrid, k_rot90: int, flip: bool = False) -> FloorPlanGrid:
    """Rotate a grid by ``k_rot90`` quarter turns counter-clockwise (x right, y up), then mirror x.

    Segment labels are carried along exactly, so walls and doors stay on the boundary.
    """
    k = k_rot90 % 4
    cells, sh, sv = grid.cells, grid.seg_h, grid.seg_v
    for _ in range(k):
        # (i, j) -> (j, n-1-i) in (row, col): a CCW quarter turn with y up equals np.rot90 with k=-1 on
        # arrays whose row index grows with y.
        cells, sh, sv = np.rot90(cells, -1), np.rot90(sv, -1), np.rot90(sh, -1)
    if flip:
        cells, sh, sv = cells[:, ::-1], sh[:, ::-1], sv[:, ::-1]
    return FloorPlanGrid(
        np.ascontiguousarray(cells), np.ascontiguousarray(sh), np.ascontiguousarray(sv), grid.cell_size_m
    )
