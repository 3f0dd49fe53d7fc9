"""The wall-boundary loop of a footprint (paper Sec. 4.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid._polygons import FOUR_CONNECTED, largest_component

HORIZONTAL = 0
VERTICAL = 1


@dataclass(frozen=True, slots=True, eq=False)
class BoundaryLoop:
    """A closed, clockwise loop of unit boundary segments with the interior on the right.

    Attributes
    ----------
    orientation : (m,) uint8, 0 = horizontal (index into ``seg_h``), 1 = vertical (into ``seg_v``).
    index : (m, 2) int64, (i, j) of the segment in ``seg_h`` or ``seg_v``.
    start_m, end_m : (m, 2) float64, segment endpoints in traversal order, grid-frame metres.
    inside_cell : (m, 2) int64, (i, j) of the interior cell on the right of the segment.
    is_corner_after : (m,) bool, the loop turns between segment k and segment k+1.
    cell_size_m : side of a cell, metres.
    """

    orientation: NDArray[np.uint8]
    index: NDArray[np.int64]
    start_m: NDArray[np.float64]
    end_m: NDArray[np.float64]
    inside_cell: NDArray[np.int64]
    is_corner_after: NDArray[np.bool_]
    cell_size_m: float

    def __len__(self) -> int:
        return int(self.orientation.shape[0])

    @property
    def direction(self) -> NDArray[np.float64]:
        """(m, 2) unit direction of each segment in traversal order."""
        d = self.end_m - self.start_m
        return np.asarray(d / np.linalg.norm(d, axis=1, keepdims=True))

    def distance_to_corner_m(self) -> NDArray[np.float64]:
        """(m,) distance along the loop from each segment's midpoint to the nearest corner, metres."""
        m = len(self)
        corners = np.nonzero(self.is_corner_after)[0]  # corner lies at the end of segment k
        if corners.size == 0:
            return np.full(m, np.inf)
        k = np.arange(m)[:, None]
        # Corner after segment c sits at arc position c + 1 (in segments); midpoint of k at k + 0.5.
        d = np.abs((k + 0.5) - (corners[None, :] + 1.0))
        d = np.minimum(d, m - d)
        return np.asarray(d.min(axis=1) * self.cell_size_m)

    def opposite(self) -> NDArray[np.int64]:
        """(m,) for every segment, the loop index of the facing segment across the interior.

        The ray from the segment's midpoint into the interior (to its right) is followed through
        interior cells until it leaves; the boundary segment it crosses there is the opposite one
        (as in PlanIT's room graph).
        """
        m = len(self)
        n = int(max(self.index.max(), self.inside_cell.max())) + 2
        # loop index of every segment, by orientation and (i, j); -1 where the loop has none
        lut = np.full((2, n + 1, n + 1), -1, dtype=np.int64)
        lut[self.orientation, self.index[:, 0], self.index[:, 1]] = np.arange(m)
        d = self.direction
        # Right-hand normal of the direction (dx, dy) is (dy, -dx): the step into the interior.
        step_x = np.rint(d[:, 1]).astype(np.int64)
        step_y = np.rint(-d[:, 0]).astype(np.int64)
        o = self.orientation.astype(np.int64)
        horizontal = o == HORIZONTAL
        # every ray, one cell per step, all steps at once: it leaves the grid within n + 1 steps
        t = np.arange(n + 2)
        ci = self.inside_cell[:, :1] + t * step_y[:, None]  # (m, steps)
        cj = self.inside_cell[:, 1:] + t * step_x[:, None]
        # the segment crossed when leaving cell (ci, cj) along the ray
        ei = ci + (horizontal & (step_y > 0))[:, None]
        ej = cj + (~horizontal & (step_x > 0))[:, None]
        inside = (ei >= 0) & (ej >= 0) & (ei <= n) & (ej <= n)
        hit = np.full(ei.shape, -1, dtype=np.int64)
        oo = np.broadcast_to(o[:, None], ei.shape)
        hit[inside] = lut[oo[inside], ei[inside], ej[inside]]
        found = hit >= 0
        first = np.argmax(found, axis=1)
        rows = np.arange(m)
        # a closed loop always finds one; itself otherwise
        out: NDArray[np.int64] = np.where(found[rows, first], hit[rows, first], rows)
        return out


def extract_boundary_loop(interior: NDArray[np.bool_], cell_size_m: float = 0.25) -> BoundaryLoop:
    """The outer wall loop of the largest 4-connected interior component.

    Holes are filled first, so the loop is simple. It starts at the lowest, then leftmost,
    horizontal segment and runs clockwise (x right, y up), the interior on its right.

    Parameters
    ----------
    interior : (n, n) bool, the interior map.
    cell_size_m : side of a cell, metres.

    Raises
    ------
    EmptyGeometryError
        If there is no interior cell.
    """
    a = np.asarray(interior, dtype=bool)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"interior has shape {a.shape}, expected a square (n, n)")
    comp = largest_component(a)
    if not comp.any():
        raise EmptyGeometryError("no interior cell: there is no boundary loop")
    comp = ndimage.binary_fill_holes(comp, structure=FOUR_CONNECTED)
    n = a.shape[0]
    rows = np.pad(comp, ((1, 1), (0, 0)))
    cols = np.pad(comp, ((0, 0), (1, 1)))
    below, above = rows[:-1], rows[1:]  # h[i, j]: cell (i-1, j) below, (i, j) above
    left, right = cols[:, :-1], cols[:, 1:]  # v[i, j]: cell (i, j-1) left, (i, j) right

    # Directed edges on the lattice of corners (x = j, y = i), interior on the right.
    def pairs(a: NDArray[np.intp], b: NDArray[np.intp]) -> NDArray[np.intp]:
        return np.stack([a, b], axis=1)  # (k, 2), as np.c_[a, b]

    ei, ej = np.nonzero(above & ~below)  # interior above: go west
    e1 = (pairs(ej + 1, ei), pairs(ej, ei), HORIZONTAL, pairs(ei, ej), pairs(ei, ej))
    ei2, ej2 = np.nonzero(below & ~above)  # interior below: go east
    e2 = (pairs(ej2, ei2), pairs(ej2 + 1, ei2), HORIZONTAL, pairs(ei2, ej2), pairs(ei2 - 1, ej2))
    ei3, ej3 = np.nonzero(right & ~left)  # interior on the right: go north
    e3 = (pairs(ej3, ei3), pairs(ej3, ei3 + 1), VERTICAL, pairs(ei3, ej3), pairs(ei3, ej3))
    ei4, ej4 = np.nonzero(left & ~right)  # interior on the left: go south
    e4 = (pairs(ej4, ei4 + 1), pairs(ej4, ei4), VERTICAL, pairs(ei4, ej4), pairs(ei4, ej4 - 1))
    groups = (e1, e2, e3, e4)
    start = np.concatenate([g[0] for g in groups]).astype(np.int64)
    end = np.concatenate([g[1] for g in groups]).astype(np.int64)
    orient = np.concatenate([np.full(len(g[0]), g[2], dtype=np.uint8) for g in groups])
    index = np.concatenate([g[3] for g in groups]).astype(np.int64)
    inside = np.concatenate([g[4] for g in groups]).astype(np.int64)

    key = start[:, 0] * (n + 2) + start[:, 1]
    order = np.argsort(key)
    sorted_keys = key[order]
    end_key = end[:, 0] * (n + 2) + end[:, 1]
    pos = np.searchsorted(sorted_keys, end_key)
    if np.any(pos >= len(order)) or np.any(sorted_keys[np.minimum(pos, len(order) - 1)] != end_key):
        raise InvalidInputError("the interior boundary is not a closed loop")  # pragma: no cover
    succ = order[pos]

    # Canonical start: the horizontal segment with the lowest y, then lowest x.
    horizontal = np.nonzero(orient == HORIZONTAL)[0]
    first = horizontal[np.lexsort((index[horizontal, 1], index[horizontal, 0]))[0]]
    m = len(start)
    nxt = succ.tolist()
    walked = [int(first)] * m
    k = walked[0]
    for t in range(m):
        walked[t] = k
        k = nxt[k]
    seq = np.asarray(walked, dtype=np.int64)
    if k != first:  # pragma: no cover - guaranteed by hole filling
        raise InvalidInputError("the interior boundary has more than one loop")
    o = orient[seq]
    c = float(cell_size_m)
    return BoundaryLoop(
        orientation=o,
        index=index[seq],
        start_m=start[seq].astype(np.float64) * c,
        end_m=end[seq].astype(np.float64) * c,
        inside_cell=inside[seq],
        is_corner_after=np.asarray(o != np.roll(o, -1)),
        cell_size_m=c,
    )
