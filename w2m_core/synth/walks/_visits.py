"""The ``"visits"`` walk (goal-directed).

A door, furniture items and points of interest, in random order; described in
:mod:`w2m_core.synth.walks`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.synth.walks._endpoints import other_waypoint, start_and_end
from w2m_core.synth.walks._room import Room, Waypoint
from w2m_core.synth.walks._route import RouteFinder

F64 = NDArray[np.float64]


def plan_visits(room: Room, routes: RouteFinder, rng: np.random.Generator) -> F64:
    """Door -> furniture items and points of interest in random order (sometimes back to the door)."""
    p = room.params
    ii, jj = room.candidates()
    start, end = start_and_end(room, rng)
    if start is None:
        q = int(room.weighted_choice(ii, jj, rng)[0])
        start = room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True)
    pois: list[Waypoint] = []
    # free cells next to each furniture region (8-neighbourhood)
    labels, k = ndimage.label(room.furniture, structure=np.ones((3, 3), bool))
    if k and p.visits_n_furniture_max > 0:
        grown = ndimage.grey_dilation(labels, size=(3, 3))
        fi, fj = np.nonzero(room.free & (grown > 0))
        if fi.size:
            lab = grown[fi, fj]
            present = np.unique(lab)
            n_f = int(rng.integers(1, min(p.visits_n_furniture_max, present.size) + 1))
            for lb in rng.permutation(present)[:n_f]:
                sel = np.nonzero(lab == lb)[0]
                q = int(sel[rng.integers(sel.size)])
                pois.append(room.waypoint(int(fi[q]), int(fj[q]), rng, jitter=False))
    n_x = int(rng.integers(p.visits_n_poi_range[0], p.visits_n_poi_range[1] + 1))
    if not pois and n_x < 1:
        n_x = 1
    # points of interest: open floor (weighted by clearance) or the front of a wall
    wall_front = room.free & ~ndimage.binary_erosion(
        room.free | room.furniture, structure=np.ones((3, 3), bool)
    )
    wi, wj = np.nonzero(wall_front)
    for _ in range(n_x):
        if wi.size and rng.random() < 0.5:
            q = int(rng.integers(wi.size))
            pois.append(room.waypoint(int(wi[q]), int(wj[q]), rng, jitter=False))
        else:
            q = int(room.weighted_choice(ii, jj, rng)[0])
            pois.append(room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True))
    order = rng.permutation(len(pois))
    seq: list[Waypoint] = [start]
    for n_done, q in enumerate(order):
        if n_done > 0 and rng.random() < p.visits_return_prob:
            seq.append(start)
        seq.append(pois[int(q)])
    if end is not None:
        seq.append(end)
    seq = [
        w
        for n_, w in enumerate(seq)
        if n_ == 0 or w.node != seq[n_ - 1].node or not np.allclose(w.xy, seq[n_ - 1].xy)
    ]
    if len(seq) < 2:
        seq.append(other_waypoint(room, rng, seq[0].node))
    return routes.route(seq)
