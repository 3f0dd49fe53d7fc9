"""The route finder: shortest grid paths between waypoints, string-pulled and rounded.

Legs between two waypoints follow Dijkstra shortest paths on the room's grid graph: the penalised
graph (which keeps a path in the shrunk free space unless that disconnects its ends) between plain
waypoints, the whole free space for legs that end at a door. Every grid path is string-pulled into an
any-angle polyline (line of sight in the allowed cells with a clearance of ``los_clearance_m``) and a
whole route is rounded with a bounded Chaikin pass that keeps every corner cut in free space.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.sparse.csgraph import dijkstra

from w2m_core.errors import InvalidInputError
from w2m_core.synth.walks._polyline import dedupe
from w2m_core.synth.walks._room import Room, Waypoint

F64 = NDArray[np.float64]
Bool = NDArray[np.bool_]
Int = NDArray[np.intp]

_NONE = -9999  # scipy's "no predecessor"
_NB9 = np.array([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)], dtype=np.intp)
_OFFSETS = np.unique(np.round(1.5 ** np.arange(30)).astype(np.intp))


class RouteFinder:
    """Routes through one room; Dijkstra rows are computed once per source and kept."""

    def __init__(self, room: Room) -> None:
        self.room = room
        self.params = room.params
        self._rows: dict[tuple[bool, int], tuple[F64, NDArray[np.int32]]] = {}
        self._allowed = room.shrunk.copy()

    # ---- shortest paths ---------------------------------------------------------------------------
    def ensure(self, full: bool, nodes: Sequence[int]) -> None:
        """Run Dijkstra (once, batched) from every node not yet done, on the chosen graph."""
        todo = sorted({int(x) for x in nodes if (full, int(x)) not in self._rows})
        if not todo:
            return
        g = self.room.g_full if full else self.room.g_pen
        dist, pred = dijkstra(g, directed=True, indices=todo, return_predecessors=True)
        for k, src in enumerate(todo):
            self._rows[(full, src)] = (dist[k], pred[k])

    def dist_row(self, full: bool, src: int) -> F64:
        """(N,) shortest-path lengths from node ``src`` to every node (inf where unreachable)."""
        self.ensure(full, [src])
        return self._rows[(full, src)][0]

    def trace(self, full: bool, src: int, dst: int) -> Int:
        """Grid nodes of the shortest path from ``src`` to ``dst`` (both included)."""
        self.ensure(full, [src])
        pred = self._rows[(full, src)][1]
        path = [dst]
        node = dst
        while node != src:
            node = int(pred[node])
            if node == _NONE:
                raise InvalidInputError("internal: no path between two free cells of one component")
            path.append(node)
        path.reverse()
        return np.asarray(path, dtype=np.intp)

    def leg(self, a: Waypoint, b: Waypoint) -> F64:
        """The string-pulled any-angle polyline from ``a`` to ``b`` (metres, (k, 2))."""
        if a.node == b.node:
            return np.stack([a.xy, b.xy])
        if b.is_door and not a.is_door:
            nodes = self.trace(True, b.node, a.node)[::-1]
        else:
            nodes = self.trace(a.is_door or b.is_door, a.node, b.node)
        ij = self.room.node_ij[nodes]
        pts = self.room.centre(ij)
        pts[0], pts[-1] = a.xy, b.xy
        # allowed: the shrunk space plus a one-cell neighbourhood of the path where it leaves it
        out = ij[~self.room.shrunk[ij[:, 0], ij[:, 1]]]
        if out.size:
            nb = (out[:, None, :] + _NB9[None]).reshape(-1, 2)
            nb = nb[
                (nb[:, 0] >= 0)
                & (nb[:, 0] < self.room.shape[0])
                & (nb[:, 1] >= 0)
                & (nb[:, 1] < self.room.shape[1])
            ]
            self._allowed[nb[:, 0], nb[:, 1]] = self.room.free[nb[:, 0], nb[:, 1]]
            try:
                return self._pull(pts)
            finally:
                self._allowed[nb[:, 0], nb[:, 1]] = self.room.shrunk[nb[:, 0], nb[:, 1]]
        return self._pull(pts)

    def route(self, waypoints: Sequence[Waypoint]) -> F64:
        """Concatenated legs through the waypoints, in order."""
        pen = [w.node for w in waypoints if not w.is_door]
        self.ensure(False, pen)
        self.ensure(True, [w.node for w in waypoints if w.is_door])
        parts = [waypoints[0].xy[None, :]]
        for a, b in itertools.pairwise(waypoints):
            parts.append(self.leg(a, b)[1:])
        return np.concatenate(parts)

    # ---- any-angle paths --------------------------------------------------------------------------
    def _visible(self, p0: F64, q: F64) -> Bool:
        """(k,) whether each segment p0 -> q[k] stays in the allowed cells with clearance."""
        d = q - p0
        length = np.hypot(d[:, 0], d[:, 1])
        step = 0.25 * self.room.c
        cnt = np.ceil(length / step).astype(np.intp) + 1
        starts = np.concatenate([[0], np.cumsum(cnt)[:-1]])
        seg = np.repeat(np.arange(q.shape[0]), cnt)
        local = np.arange(int(cnt.sum())) - starts[seg]
        t = local / np.maximum(cnt[seg] - 1, 1)
        pts = p0 + t[:, None] * d[seg]
        i, j = self.room.cell_of(pts)
        ok = self._allowed[i, j] & self.room.clear(pts, self.params.los_clearance_m)
        return np.asarray(np.logical_and.reduceat(ok, starts))

    def _pull(self, pts: F64) -> F64:
        """Greedy string pulling of a grid path (line of sight to the farthest reachable vertex)."""
        m = pts.shape[0]
        if m <= 2:
            return pts
        out = [0]
        i = 0
        while i < m - 1:
            span = m - 1 - i
            offs = np.unique(np.concatenate([_OFFSETS[span > _OFFSETS], [span]]))
            cand = i + offs
            vis = self._visible(pts[i], pts[cand])
            k = int(np.argmin(vis)) if not vis.all() else vis.size
            if k == vis.size:
                nxt = int(cand[-1])
            else:
                lo = int(cand[k - 1]) if k > 0 else i + 1
                hi = int(cand[k])
                if hi - lo > 1:
                    inner = np.arange(lo + 1, hi)
                    vis2 = self._visible(pts[i], pts[inner])
                    k2 = int(np.argmin(vis2)) if not vis2.all() else vis2.size
                    nxt = lo + k2
                else:
                    nxt = lo
            out.append(nxt)
            i = nxt
        return pts[out]

    def smooth(self, pts: F64) -> F64:
        """Bounded Chaikin corner cutting; a corner is kept where its cut would leave free space."""
        p = dedupe(pts)
        r_chk = min(0.5 * self.params.los_clearance_m, 0.05)
        for k in range(self.params.smoothing_passes):
            cut = self.params.smoothing_cut_m / 2**k
            if p.shape[0] < 3 or cut <= 0:
                break
            prev, mid, nxt = p[:-2], p[1:-1], p[2:]
            vp, vn = prev - mid, nxt - mid
            lp, ln = np.hypot(vp[:, 0], vp[:, 1]), np.hypot(vn[:, 0], vn[:, 1])
            a = mid + vp * np.minimum(0.25, cut / np.maximum(lp, 1e-12))[:, None]
            b = mid + vn * np.minimum(0.25, cut / np.maximum(ln, 1e-12))[:, None]
            cosang = np.sum(vp * vn, axis=1) / np.maximum(lp * ln, 1e-12)
            bend = cosang > -0.9994  # more than ~2 degrees off straight
            t = np.linspace(0.0, 1.0, 7)
            chord = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
            ok = self.room.clear(chord.reshape(-1, 2), r_chk).reshape(chord.shape[:2]).all(axis=1) & bend
            pairs = np.stack([np.where(ok[:, None], a, mid), np.where(ok[:, None], b, mid)], axis=1)
            keep = np.stack([np.ones_like(ok), ok], axis=1).ravel()
            p = np.concatenate([p[:1], pairs.reshape(-1, 2)[keep], p[-1:]])
        return p
