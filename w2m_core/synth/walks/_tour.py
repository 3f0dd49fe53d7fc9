"""The ``"tour"`` walk (paper Sec. 6, after DISCOMAN).

Stratified samples, furniture loops and doors in travelling-salesman order; described in
:mod:`w2m_core.synth.walks`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.synth.walks._endpoints import other_waypoint, start_and_end
from w2m_core.synth.walks._room import Room, Waypoint
from w2m_core.synth.walks._route import RouteFinder
from w2m_core.synth.walks._tsp import tsp_order

F64 = NDArray[np.float64]


def _furniture_loops(room: Room, rng: np.random.Generator) -> list[list[Waypoint]]:
    """Four points around the bounding box of each furniture region; loops with a blocked point dropped."""
    labels, k = ndimage.label(room.furniture, structure=np.ones((3, 3), bool))
    if k == 0:
        return []
    loops: list[list[Waypoint]] = []
    lo, hi = room.params.loop_margin_range_m
    for sl in ndimage.find_objects(labels):
        if sl is None:
            continue
        x0, x1 = room.origin[0] + sl[1].start * room.c, room.origin[0] + sl[1].stop * room.c
        y0, y1 = room.origin[1] + sl[0].start * room.c, room.origin[1] + sl[0].stop * room.c
        m = rng.uniform(lo, hi, (4, 2))
        pts = np.array(
            [
                [x0 - m[0, 0], y0 - m[0, 1]],
                [x1 + m[1, 0], y0 - m[1, 1]],
                [x1 + m[2, 0], y1 + m[2, 1]],
                [x0 - m[3, 0], y1 + m[3, 1]],
            ]
        )
        i, j = room.cell_of(pts)
        inside = np.all(
            (pts >= room.origin) & (pts < room.origin + np.array(room.shape[::-1]) * room.c), axis=1
        )
        if not (inside.all() and room.free[i, j].all()):
            continue
        order = np.roll(np.arange(4), -int(rng.integers(4)))
        if rng.random() < 0.5:
            order = order[::-1]
        loops.append([Waypoint(int(room.node_of[i[o], j[o]]), pts[o]) for o in order])
    return loops


def plan_tour(room: Room, routes: RouteFinder, rng: np.random.Generator) -> F64:
    """Stratified samples + furniture loops + doors, in travelling-salesman order (paper Sec. 6)."""
    p = room.params
    ii, jj = room.candidates()
    b = max(1, round(p.block_size_m / room.c))
    oi, oj = rng.integers(0, b, 2)
    block = ((ii + oi) // b) * 10_000 + (jj + oj) // b
    key = rng.exponential(size=ii.size) / np.maximum(room.dist[ii, jj], 1e-9)
    order = np.lexsort((key, block))
    first = np.concatenate([[True], block[order][1:] != block[order][:-1]])
    chosen = order[first]
    samples = [room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True) for q in chosen]
    loops = _furniture_loops(room, rng)
    start, end = start_and_end(room, rng)
    nodes: list[Waypoint] = samples + [lp[0] for lp in loops]
    n_plain = len(nodes)
    if start is None:
        if len(nodes) < 2:
            nodes.append(other_waypoint(room, rng, nodes[0].node))
            n_plain = len(nodes)
        start_idx, end_idx = int(rng.integers(len(nodes))), None
    doors_used: list[Waypoint] = []
    if start is not None:
        doors_used = [start] + [d for d in room.doors if d is not start and d is not end]
        if end is not None and end is not start:
            doors_used.append(end)
    all_nodes = nodes + doors_used
    k = len(all_nodes)
    routes.ensure(False, [w.node for w in nodes] + [w.node for lp in loops for w in lp])
    routes.ensure(True, [w.node for w in doors_used])
    dmat = np.empty((k, k))
    targets = np.array([w.node for w in all_nodes])
    for r, w in enumerate(all_nodes):
        dmat[r] = routes.dist_row(w.is_door, w.node)[targets]
    dmat = np.minimum(dmat, dmat.T)
    if start is not None:
        start_idx = n_plain
        end_idx = None if end is None else (start_idx if end is start else k - 1)
    order_idx = tsp_order(dmat, start_idx, end_idx)
    anchors = {id(lp[0]): lp for lp in loops}
    seq: list[Waypoint] = []
    for q in order_idx:
        w = all_nodes[q]
        seq.append(w)
        lp = anchors.pop(id(w), None)
        if lp is not None:
            seq.extend(lp[1:])
            seq.append(Waypoint(lp[0].node, lp[0].xy))
    if len(seq) < 2:
        seq.append(seq[0])
    return routes.route(seq)
