"""The ``"wander"`` walk (exploratory).

A momentum random walk that reflects off obstacles until it covers a drawn fraction of the room;
described in :mod:`w2m_core.synth.walks`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.signal import lfilter

from w2m_core.synth.walks._endpoints import start_and_end
from w2m_core.synth.walks._room import Room, Waypoint
from w2m_core.synth.walks._route import RouteFinder

F64 = NDArray[np.float64]


def _here(room: Room, xy: F64) -> Waypoint:
    i, j = room.cell_of(xy)
    return Waypoint(int(room.node_of[i[0], j[0]]), np.array(xy, dtype=np.float64))


_WANDER_MAX_STEPS = 20_000  # a bound on loop iterations, far above what any room needs


def plan_wander(room: Room, routes: RouteFinder, rng: np.random.Generator) -> F64:
    """Momentum random walk steered loosely along geodesic routes to unvisited 1 m blocks."""
    p = room.params
    ii, jj = room.candidates()
    start, end = start_and_end(room, rng)
    q = int(room.weighted_choice(ii, jj, rng)[0])
    first = room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=False)
    parts: list[F64] = [routes.route([start, first]) if start is not None else first.xy[None, :]]
    r_clear = min(float(rng.uniform(*p.wander_clearance_range_m)), 0.99 * room.c)
    pos = first.xy.copy()
    if not room.clear(pos, r_clear)[0]:
        r_clear = 0.45 * room.c  # a cell centre always has this clearance
    # coverage blocks of about 1 m over the candidate cells
    bsz = max(1, round(1.0 / room.c))
    cand_block = (ii // bsz) * 10_000 + jj // bsz
    blocks, inv = np.unique(cand_block, return_inverse=True)
    visited = np.zeros(blocks.size, dtype=bool)
    visited[inv[q]] = True
    target = float(rng.uniform(*p.wander_coverage_range))
    max_len = min(p.wander_max_length_m, 4.0 * blocks.size * bsz * room.c + 10.0)
    ds, chunk = 0.1, 20
    theta = float(rng.uniform(-math.pi, math.pi))
    grad = np.gradient(room.dist)
    grad_i, grad_j = np.asarray(grad[0]), np.asarray(grad[1])
    sigma = p.wander_turn_rad_per_sqrt_m * math.sqrt(ds)
    a = 1.0 - min(p.wander_goal_pull_per_m * ds, 1.0)
    walked = 0.0
    guide: F64 | None = None
    goal: Waypoint | None = None
    g_k = 0
    bounces = 0

    def mark(pts: F64) -> None:
        ci, cj = room.cell_of(pts)
        cb = (ci // bsz) * 10_000 + cj // bsz
        loc = np.clip(np.searchsorted(blocks, cb), 0, blocks.size - 1)
        visited[loc[blocks[loc] == cb]] = True

    g = q
    steps = 0
    while walked < max_len and visited.mean() < target and steps < _WANDER_MAX_STEPS:
        steps += 1
        if guide is None or goal is None:
            # the goal just reached (or the start) counts as visited even if no step landed in its block
            visited[inv[g]] = True
            todo = np.nonzero(~visited[inv])[0]
            if todo.size == 0:
                break
            g = int(todo[rng.integers(todo.size)])
            goal = room.waypoint(int(ii[g]), int(jj[g]), rng, jitter=True)
            guide = routes.route([_here(room, pos), goal])
            g_k, bounces = 1, 0
        while g_k < guide.shape[0] - 1 and np.hypot(*(guide[g_k] - pos)) < 0.5:
            g_k += 1
        if g_k >= guide.shape[0] - 1 and np.hypot(*(guide[-1] - pos)) < 0.5:
            guide = None
            continue
        if bounces >= 4:
            # stuck behind an obstacle or before a narrow passage: walk the route to the goal
            leg = routes.route([_here(room, pos), goal])
            parts.append(leg[1:])
            walked += float(np.sum(np.hypot(*np.diff(leg, axis=0).T)))
            mark(leg)
            pos = goal.xy.copy()
            d_last = leg[-1] - leg[-2] if leg.shape[0] > 1 else np.array([1.0, 0.0])
            theta = math.atan2(d_last[1], d_last[0])
            guide = None
            continue
        aim = guide[g_k]
        goal_theta = math.atan2(aim[1] - pos[1], aim[0] - pos[0])
        e0 = (theta - goal_theta + math.pi) % (2 * math.pi) - math.pi
        noise = rng.normal(0.0, sigma, chunk)
        th = goal_theta + lfilter([1.0], [1.0, -a], noise, zi=[a * e0])[0]
        new = pos + np.cumsum(ds * np.stack([np.cos(th), np.sin(th)], axis=1), axis=0)
        ok = room.clear(new, r_clear)
        n_ok = int(np.argmin(ok)) if not ok.all() else chunk
        if n_ok > 0:
            parts.append(new[:n_ok])
            pos = new[n_ok - 1].copy()
            theta = float(th[n_ok - 1])
            walked += n_ok * ds
            mark(new[:n_ok])
        if n_ok < chunk:
            # reflect off the obstacle: mirror the heading about the local distance-map gradient
            bounces += 1
            i0, j0 = room.cell_of(pos)
            gvec = np.array([grad_j[i0[0], j0[0]], grad_i[i0[0], j0[0]]])
            d = np.array([math.cos(theta), math.sin(theta)])
            gn = float(np.hypot(*gvec))
            if gn > 1e-9:
                nrm = gvec / gn
                if d @ nrm < 0:
                    d = d - 2 * (d @ nrm) * nrm
            base = math.atan2(d[1], d[0]) + float(rng.normal(0.0, 0.3))
            cand = base + np.linspace(-math.pi, math.pi, 24, endpoint=False)
            cand = cand[np.argsort(np.abs((cand - base + math.pi) % (2 * math.pi) - math.pi))]
            probe = pos + 2 * ds * np.stack([np.cos(cand), np.sin(cand)], axis=1)
            good = room.clear(probe, r_clear) & room.clear(pos + 0.5 * (probe - pos), r_clear)
            if not good.any():
                bounces = 4
                continue
            theta = float(cand[int(np.argmax(good))])
    if end is not None:
        parts.append(routes.route([_here(room, pos), end])[1:])
    return np.concatenate(parts)
