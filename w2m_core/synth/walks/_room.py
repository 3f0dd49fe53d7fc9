"""The room a walk is planned in: the grid cropped to its interior, free space, distance map, grid graphs, doors.

The free space is the largest 8-connected component of IN cells (diagonal moves need both side cells
free); the *shrunk* free space loses ``wall_buffer_cells`` cells along walls and furniture. Two
graphs over the free cells hold the step lengths (metres) and the lengths weighted by
``outside_shrunk_cost`` outside the shrunk space. Every door gives one waypoint: the interior cell in
front of the middle of its straight run of segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from w2m_core.errors import InvalidInputError
from w2m_core.synth.walks._params import WalkSimParams
from w2m_core.types import Cell, FloorPlanGrid

F64 = NDArray[np.float64]
Bool = NDArray[np.bool_]
Int = NDArray[np.intp]

_PAD = 2  # OUT cells kept around the interior when cropping


@dataclass(slots=True)
class Waypoint:
    """A point a walk passes: its grid node, its position (metres, grid frame), whether it is a door."""

    node: int
    xy: F64
    is_door: bool = False


class Room:
    """Everything a planner needs about one grid, computed once per call (cropped to the interior)."""

    def __init__(self, grid: FloorPlanGrid, params: WalkSimParams) -> None:
        cells = np.asarray(grid.cells)
        interior = cells != Cell.OUT
        if not interior.any():
            raise InvalidInputError(
                "the grid has no interior cell (every cell is OUT); a walk needs a room with IN cells"
            )
        free_full = cells == Cell.IN
        if not free_full.any():
            raise InvalidInputError(
                "the grid has no free cell (the interior is all furniture); a walk needs IN cells"
            )
        c = float(grid.cell_size_m)
        rows = np.nonzero(interior.any(axis=1))[0]
        cols = np.nonzero(interior.any(axis=0))[0]
        r0, r1, c0, c1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
        padded = np.pad(cells, _PAD)
        crop = padded[r0 : r1 + 1 + 2 * _PAD, c0 : c1 + 1 + 2 * _PAD]
        self.c = c
        self.params = params
        self.off_ij = (r0 - _PAD, c0 - _PAD)  # crop (a, b) is grid cell (a + off_i, b + off_j)
        self.origin = np.array([(c0 - _PAD) * c, (r0 - _PAD) * c], dtype=np.float64)
        free = crop == Cell.IN
        self.furniture = crop == Cell.FURN
        self.shape = free.shape
        # every point is clamped into the outer ring of OUT cells (the crop has _PAD >= 2 of them)
        self._hi = np.array([free.shape[1] - 1.0 - 1e-9, free.shape[0] - 1.0 - 1e-9])
        # distance (cells) from free cell centres to the nearest occupied cell centre
        self.dist = np.asarray(ndimage.distance_transform_edt(free), dtype=np.float64)

        # grid graph on all free cells (8-connected, no corner cutting); components
        node_of = np.full(free.shape, -1, dtype=np.intp)
        n_nodes = int(free.sum())
        node_of[free] = np.arange(n_nodes)
        self.node_ij = np.argwhere(free)  # (N, 2) crop (row, col), row-major = node order
        u, v, length = _grid_edges(free, node_of, c)
        self.n_nodes = n_nodes
        if u.size:
            _, comp = connected_components(
                csr_matrix((np.ones(u.size), (u, v)), shape=(n_nodes, n_nodes)), directed=False
            )
        else:
            comp = np.arange(n_nodes)
        sizes = np.bincount(comp)
        best = int(np.argmax(sizes))
        if sizes[best] < 2:
            raise InvalidInputError(
                "the free space has no two connected free cells; a walk needs room to move"
            )
        in_comp = comp == best
        self.free = np.zeros_like(free)
        self.free[self.node_ij[in_comp, 0], self.node_ij[in_comp, 1]] = True
        shrunk = self.free.copy()
        if params.wall_buffer_cells > 0:
            shrunk = (
                ndimage.binary_erosion(
                    free, structure=np.ones((3, 3), bool), iterations=params.wall_buffer_cells, border_value=0
                )
                & self.free
            )
        self.shrunk = np.asarray(shrunk, dtype=bool)
        self.node_of = np.where(self.free, node_of, -1)

        cost = np.where(self.shrunk, 1.0, params.outside_shrunk_cost)[free]
        w_pen = length * 0.5 * (cost[u] + cost[v])
        uu, vv = np.concatenate([u, v]), np.concatenate([v, u])
        self.g_full = csr_matrix((np.concatenate([length, length]), (uu, vv)), shape=(n_nodes, n_nodes))
        self.g_pen = csr_matrix((np.concatenate([w_pen, w_pen]), (uu, vv)), shape=(n_nodes, n_nodes))
        self.doors = self._find_doors(grid)

    # ---- coordinates ------------------------------------------------------------------------------
    def centre(self, ij: Int) -> F64:
        """(k, 2) metres of crop cells (k, 2) (row, col)."""
        ij = np.asarray(ij).reshape(-1, 2)
        return self.origin + (ij[:, ::-1].astype(np.float64) + 0.5) * self.c

    def _grid_coords(self, xy: F64) -> F64:
        """(k, 2) continuous (col, row) crop coordinates, clamped into the crop's outer OUT ring."""
        q = (np.asarray(xy, dtype=np.float64).reshape(-1, 2) - self.origin) / self.c
        return np.clip(q, 1.0, self._hi)

    def cell_of(self, xy: F64) -> tuple[Int, Int]:
        """Crop (rows, cols) of the cells holding the points (points outside map to OUT cells)."""
        q = self._grid_coords(xy).astype(np.intp)
        return q[:, 1], q[:, 0]

    def clear(self, xy: F64, r_m: float, mask: Bool | None = None) -> Bool:
        """(k,) whether the box of half-width ``r_m`` (<= one cell) around each point lies in ``mask``."""
        m = (self.free if mask is None else mask).ravel()
        q = self._grid_coords(xy)
        r = min(r_m / self.c, 0.999)
        offs = (-r, r) if r <= 0.5 else (-r, 0.0, r)
        w = self.shape[1]
        ok = np.ones(q.shape[0], dtype=bool)
        for dy in offs:
            row = (q[:, 1] + dy).astype(np.intp) * w
            for dx in offs:
                ok &= m[row + (q[:, 0] + dx).astype(np.intp)]
        return ok

    # ---- doors ------------------------------------------------------------------------------------
    def _find_doors(self, grid: FloorPlanGrid) -> list[Waypoint]:
        """One waypoint per straight run of door segments: the interior cell in front of its middle."""
        n = grid.n_cells
        interior = np.asarray(grid.cells) != Cell.OUT
        found: list[tuple[int, int]] = []
        for door, structure, horizontal in (
            (grid.door_h, np.array([[0, 0, 0], [1, 1, 1], [0, 0, 0]]), True),
            (grid.door_v, np.array([[0, 1, 0], [0, 1, 0], [0, 1, 0]]), False),
        ):
            if not door.any():
                continue
            labels, k = ndimage.label(door, structure=structure)
            idx = np.argwhere(labels > 0)
            lab = labels[idx[:, 0], idx[:, 1]]
            order = np.lexsort((idx[:, 1], idx[:, 0], lab))
            idx, lab = idx[order], lab[order]
            starts = np.searchsorted(lab, np.arange(1, k + 1))
            ends = np.searchsorted(lab, np.arange(1, k + 1), side="right")
            for s, e in zip(starts, ends, strict=True):
                i, j = (int(x) for x in idx[(s + e - 1) // 2])
                # (above, below) of a horizontal segment, (right, left) of a vertical one
                sides = [(i, j), (i - 1, j)] if horizontal else [(i, j), (i, j - 1)]
                for a, b in sides:
                    if 0 <= a < n and 0 <= b < n and interior[a, b]:
                        found.append((a - self.off_ij[0], b - self.off_ij[1]))
                        break
        doors: list[Waypoint] = []
        seen: set[int] = set()
        far: tuple[NDArray[np.intp], ...] | None = None
        for a, b in found:
            if not self.free[a, b]:
                if self.furniture[a, b]:  # a door blocked by furniture: use the nearest free cell
                    if far is None:
                        _, inds = ndimage.distance_transform_edt(~self.free, return_indices=True)
                        far = (inds[0], inds[1])
                    a, b = int(far[0][a, b]), int(far[1][a, b])
                else:
                    continue  # the door opens onto another, unreachable part of the free space
            node = int(self.node_of[a, b])
            if node < 0 or node in seen:
                continue
            seen.add(node)
            doors.append(Waypoint(node, self.centre(np.array([a, b]))[0], True))
        return doors

    # ---- sampling helpers -------------------------------------------------------------------------
    def candidates(self) -> tuple[Int, Int]:
        mask = self.shrunk if self.shrunk.any() else self.free
        ii, jj = np.nonzero(mask)
        return ii, jj

    def waypoint(self, i: int, j: int, rng: np.random.Generator, jitter: bool) -> Waypoint:
        xy = self.centre(np.array([i, j]))[0]
        if jitter and self.shrunk[i, j]:
            xy = xy + rng.uniform(-0.4, 0.4, 2) * self.c
        return Waypoint(int(self.node_of[i, j]), xy)

    def weighted_choice(self, ii: Int, jj: Int, rng: np.random.Generator, k: int = 1) -> Int:
        """Indices of ``k`` distinct cells drawn with probability proportional to their distance map."""
        w = self.dist[ii, jj]
        key = rng.exponential(size=ii.size) / np.maximum(w, 1e-9)
        return np.argsort(key)[:k]


def _grid_edges(free: Bool, node_of: Int, c: float) -> tuple[Int, Int, F64]:
    """Undirected 8-connected edges between free cells; diagonals need both side cells free."""
    h, w = free.shape
    us: list[Int] = []
    vs: list[Int] = []
    ls: list[F64] = []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        si, ti = slice(0, h - di), slice(di, h)
        if dj >= 0:
            sj, tj = slice(0, w - dj), slice(dj, w)
        else:
            sj, tj = slice(-dj, w), slice(0, w + dj)
        ok = free[si, sj] & free[ti, tj]
        if di and dj:
            ok &= free[si, tj] & free[ti, sj]
        us.append(node_of[si, sj][ok])
        vs.append(node_of[ti, tj][ok])
        ls.append(np.full(int(ok.sum()), c * math.hypot(di, dj)))
    return np.concatenate(us), np.concatenate(vs), np.concatenate(ls)
