"""Occupancy grid of the free floor, its walkable part and shortest paths on it.

The grid has 0.1 m cells. A cell is *free* when its centre is inside the footprint and outside all
furniture. Its *clearance* is the distance from its centre to the nearest non-free cell, less half
a cell. A cell is *walkable* when its clearance is at least the body radius, or when it lies in
the walking corridor in front of a door (people do brush past door jambs).
Paths come from Dijkstra on the 8-connected walkable cells; a step costs its length times
``1 + wall_penalty * max(0, 1 - clearance / 0.6 m)``, so walkers keep some distance from
obstacles when they can.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import shapely
from scipy import ndimage, sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree
from shapely.geometry import Polygon

from .doors import Door

CELL_M = 0.1
BODY_RADIUS_M = 0.25
CORRIDOR_DEPTH_M = 0.7
CORRIDOR_SHRINK_M = 0.15
PREFERRED_CLEARANCE_M = 0.6


class FloorGrid:
    """Rasterised room: free cells, clearance and walkable cells.

    Parameters
    ----------
    footprint : Polygon
        Room footprint.
    doors : list of Door
        The room's doors (their corridors are walkable).
    furniture : list of Polygon
        Furniture pieces.
    body_radius_m : float
        Obstacle inflation radius.
    """

    def __init__(
        self,
        footprint: Polygon,
        doors: list[Door],
        furniture: list[Polygon],
        body_radius_m: float = BODY_RADIUS_M,
    ) -> None:
        minx, miny, maxx, maxy = footprint.bounds
        self.x0_m = minx - 2 * CELL_M
        self.y0_m = miny - 2 * CELL_M
        self.nx = int(np.ceil((maxx - minx) / CELL_M)) + 4
        self.ny = int(np.ceil((maxy - miny) / CELL_M)) + 4
        self.xc_m = self.x0_m + (np.arange(self.nx) + 0.5) * CELL_M
        self.yc_m = self.y0_m + (np.arange(self.ny) + 0.5) * CELL_M
        self.body_radius_m = body_radius_m
        self.inside = self.rasterize(footprint)
        self.corridor = np.zeros_like(self.inside)
        for door in doors:
            self.corridor |= self.rasterize(door.zone(CORRIDOR_DEPTH_M, shrink_m=CORRIDOR_SHRINK_M))
        self.furniture = np.zeros_like(self.inside)
        for piece in furniture:
            self.furniture |= self.rasterize(piece)
        self.update()

    def rasterize(self, poly: Polygon) -> np.ndarray:
        """Boolean ``(ny, nx)`` mask of the cells whose centres lie in ``poly``."""
        mask = np.zeros((self.ny, self.nx), dtype=bool)
        minx, miny, maxx, maxy = poly.bounds
        i0 = max(int(np.floor((minx - self.x0_m) / CELL_M)), 0)
        i1 = min(int(np.ceil((maxx - self.x0_m) / CELL_M)) + 1, self.nx)
        j0 = max(int(np.floor((miny - self.y0_m) / CELL_M)), 0)
        j1 = min(int(np.ceil((maxy - self.y0_m) / CELL_M)) + 1, self.ny)
        if i1 <= i0 or j1 <= j0:
            return mask
        gx, gy = np.meshgrid(self.xc_m[i0:i1], self.yc_m[j0:j1])
        mask[j0:j1, i0:i1] = shapely.contains_xy(poly, gx, gy)
        return mask

    def update(self) -> None:
        """Recompute free, clearance and walkable masks after a furniture change."""
        self.free = self.inside & ~self.furniture
        self.clearance_m = ndimage.distance_transform_edt(self.free) * CELL_M - 0.5 * CELL_M
        self.walkable = (self.clearance_m >= self.body_radius_m) | (self.corridor & self.free)
        self._graph: sparse.csr_matrix | None = None
        self._tree: cKDTree | None = None

    def add_furniture(self, mask: np.ndarray) -> None:
        """Mark the cells of ``mask`` as furniture and refresh the derived masks."""
        self.furniture |= mask
        self.update()

    def main_component(self) -> np.ndarray:
        """Walkable cells of the component (8-neighbourhood) holding most door-corridor cells."""
        labels, _ = ndimage.label(self.walkable, structure=np.ones((3, 3), dtype=int))
        seeds = labels[self.corridor & self.walkable]
        seeds = seeds[seeds > 0]
        if seeds.size == 0:
            return np.zeros_like(self.walkable)
        return np.asarray(labels == np.bincount(seeds).argmax())

    def cell_of(self, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column indices of the cells holding the points ``xy_m`` (clipped to the grid)."""
        xy_m = np.atleast_2d(xy_m)
        col = np.clip(((xy_m[:, 0] - self.x0_m) / CELL_M).astype(int), 0, self.nx - 1)
        row = np.clip(((xy_m[:, 1] - self.y0_m) / CELL_M).astype(int), 0, self.ny - 1)
        return row, col

    def centre_of(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Cell-centre coordinates in metres, ``(n, 2)``."""
        return np.column_stack([self.xc_m[cols], self.yc_m[rows]])

    # --- shortest paths --------------------------------------------------------------------------

    def _build(self, wall_penalty: float) -> None:
        """Build the walkable-cell graph and the nearest-cell tree."""
        rows, cols = np.nonzero(self.main_component())
        self.node_of = -np.ones((self.ny, self.nx), dtype=np.int64)
        self.node_of[rows, cols] = np.arange(rows.size)
        self.node_rows, self.node_cols = rows, cols
        penalty = 1.0 + wall_penalty * np.clip(1.0 - self.clearance_m / PREFERRED_CLEARANCE_M, 0, 1)
        src: list[np.ndarray] = []
        dst: list[np.ndarray] = []
        weight: list[np.ndarray] = []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r2, c2 = rows + dr, cols + dc
            ok = (r2 >= 0) & (r2 < self.ny) & (c2 >= 0) & (c2 < self.nx)
            r1, c1, r2, c2 = rows[ok], cols[ok], r2[ok], c2[ok]
            ok = self.walkable[r2, c2]
            if dr != 0 and dc != 0:  # no diagonal squeezing between two blocked cells
                ok &= self.walkable[r1 + dr, c1] & self.walkable[r1, c1 + dc]
            r1, c1, r2, c2 = r1[ok], c1[ok], r2[ok], c2[ok]
            step_m = CELL_M * np.hypot(dr, dc)
            src.append(self.node_of[r1, c1])
            dst.append(self.node_of[r2, c2])
            weight.append(step_m * 0.5 * (penalty[r1, c1] + penalty[r2, c2]))
        n = rows.size
        self._graph = sparse.csr_matrix(
            (np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)
        )
        self._tree = cKDTree(self.centre_of(rows, cols))

    def nearest_node(self, xy_m: np.ndarray, wall_penalty: float = 1.0) -> int:
        """Graph node of the walkable cell (of the main component) nearest to a point.

        The graph is built on first use with that call's ``wall_penalty``.
        """
        if self._graph is None:
            self._build(wall_penalty)
        assert self._tree is not None
        return int(self._tree.query(np.asarray(xy_m, dtype=float))[1])

    def node_xy_m(self, nodes: np.ndarray) -> np.ndarray:
        """Cell centres of graph nodes, ``(n, 2)`` metres."""
        nodes = np.asarray(nodes, dtype=np.int64)
        return self.centre_of(self.node_rows[nodes], self.node_cols[nodes])

    def paths(self, nodes: list[int], wall_penalty: float = 1.0) -> list[np.ndarray]:
        """Shortest paths between consecutive nodes.

        Parameters
        ----------
        nodes : list of int
            Graph nodes (from :meth:`nearest_node`) to visit in order.
        wall_penalty : float
            Extra cost weight for steps close to obstacles.

        Returns
        -------
        list of numpy.ndarray
            One ``(m, 2)`` polyline of cell centres (metres) per leg.
        """
        if self._graph is None:
            self._build(wall_penalty)
        sources = sorted(set(nodes[:-1]))
        _, pred = csgraph.dijkstra(self._graph, directed=False, indices=sources, return_predecessors=True)
        row_of = {s: i for i, s in enumerate(sources)}
        legs: list[np.ndarray] = []
        for a, b in pairwise(nodes):
            chain = [b]
            p = pred[row_of[a]]
            while chain[-1] != a:
                nxt = p[chain[-1]]
                if nxt < 0:
                    raise RuntimeError("waypoints are not connected")
                chain.append(int(nxt))
            legs.append(self.node_xy_m(np.array(chain[::-1])))
        return legs
