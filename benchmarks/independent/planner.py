"""Walk planner: behaviours turned into waypoints, waypoints into a grid path.

Behaviours (this generator's own):

* ``tour``: from the entrance, a loop around the room 0.45-0.75 m inside the walls (waypoints at
  its corners and every 0.8-1.5 m, pulled onto the nearest walkable cell, i.e. in front of furniture when there is
  some), in a random direction, with 40 % of the free-standing tables circled, then one or two
  visits to open floor (clear spots) before the exit;
* ``visits``: two or three furniture pieces in random order (not a shortest tour), standing 0.4 m
  in front of each for 1-5 s (consecutive stops at least 1 m apart);
* ``wander``: a meander of 12-35 m: spots 1.5-4.5 m apart, each drawn roughly ahead of the last
  heading (sd 50 deg), an occasional pause (25 % of the spots).
Legs between waypoints are Dijkstra shortest paths on the walkable grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from .furniture import Piece
from .grid import FloorGrid

BEHAVIOURS: tuple[str, ...] = ("tour", "visits", "wander")
BEHAVIOUR_PROBS: tuple[float, ...] = (0.40, 0.35, 0.25)
WALL_PENALTY: dict[str, float] = {"tour": 0.0, "visits": 1.5, "wander": 1.5}


@dataclass
class Waypoint:
    """A place on the walk and the time spent standing there.

    Attributes
    ----------
    xy_m : numpy.ndarray
        Position, metres.
    pause_s : float
        Standing time, seconds (0 for a pass-through point).
    """

    xy_m: np.ndarray
    pause_s: float = 0.0


def _pause_s(rng: np.random.Generator, prob: float) -> float:
    """A pause of 1-5 s with probability ``prob``, else 0."""
    return float(rng.uniform(1.0, 5.0)) if rng.random() < prob else 0.0


def _open_spots(rng: np.random.Generator, grid: FloorGrid, n: int) -> list[np.ndarray]:
    """Points of open floor, drawn with probability growing with their clearance."""
    main = grid.main_component()
    clear = np.where(main, np.clip(grid.clearance_m - 0.3, 0.0, None), 0.0) ** 2
    if clear.sum() <= 0:
        clear = main.astype(float)
    flat = rng.choice(clear.size, size=n, p=(clear / clear.sum()).ravel())
    rows, cols = np.unravel_index(flat, clear.shape)
    return list(grid.centre_of(rows, cols))


def random_free_point(rng: np.random.Generator, grid: FloorGrid) -> np.ndarray:
    """A uniformly drawn point of the walkable floor (main component), metres."""
    rows, cols = np.nonzero(grid.main_component())
    i = int(rng.integers(rows.size))
    jitter = rng.uniform(-0.04, 0.04, size=2)
    return np.asarray(grid.centre_of(rows[i : i + 1], cols[i : i + 1])[0] + jitter, dtype=float)


def _tour(
    rng: np.random.Generator,
    grid: FloorGrid,
    footprint: Polygon,
    pieces: list[Piece],
    start_xy_m: np.ndarray,
) -> list[Waypoint]:
    """Waypoints of a loop along the walls plus open-floor visits."""
    inner = footprint.buffer(-rng.uniform(0.45, 0.75), join_style="mitre")
    if inner.geom_type == "MultiPolygon":
        inner = max(inner.geoms, key=lambda g: g.area)
    ring = inner.exterior if not inner.is_empty else footprint.exterior
    step_m = rng.uniform(0.8, 1.5)
    s0 = ring.project(shapely.geometry.Point(start_xy_m))
    corners_m = [ring.project(shapely.geometry.Point(c)) for c in ring.coords[:-1]]
    pos_m = np.concatenate([(s0 + np.arange(0.0, ring.length, step_m)) % ring.length, corners_m])
    rel_m = (pos_m - s0) % ring.length
    if rng.random() < 0.5:  # the other way round
        rel_m = (-rel_m) % ring.length
    points = [np.asarray(ring.interpolate(pos_m[i]).coords[0]) for i in np.argsort(rel_m)]
    points.append(points[0].copy())
    out = [Waypoint(p, _pause_s(rng, 0.1)) for p in points]
    for piece in pieces:
        if piece.edge_index < 0 and rng.random() < 0.4:
            loop = piece.visit_points()[:: 1 if rng.random() < 0.5 else -1]
            at = int(rng.integers(1, len(out)))
            out[at:at] = [Waypoint(p) for p in np.vstack([loop, loop[:1]])]
    for spot in _open_spots(rng, grid, int(rng.integers(1, 3))):
        out.append(Waypoint(spot, _pause_s(rng, 0.5)))
    return out


def _visits(rng: np.random.Generator, grid: FloorGrid, pieces: list[Piece]) -> list[Waypoint]:
    """Stops in front of two or three furniture pieces."""
    n_stops = int(rng.integers(2, 4))
    order = list(rng.permutation(len(pieces)))
    while len(order) < n_stops and pieces:
        order.append(int(rng.integers(len(pieces))))
    out: list[Waypoint] = []
    for i in order:
        candidates = pieces[i].visit_points()
        rows, cols = grid.cell_of(candidates)
        ok = candidates[grid.walkable[rows, cols] & grid.main_component()[rows, cols]]
        if out:  # a new stop, not the last one again
            ok = ok[np.hypot(*(ok - out[-1].xy_m).T) >= 1.0]
        if len(ok):
            out.append(Waypoint(ok[int(rng.integers(len(ok)))], float(rng.uniform(1.0, 5.0))))
        if len(out) == n_stops:
            break
    if not out:
        out = [Waypoint(p, float(rng.uniform(1.0, 5.0))) for p in _open_spots(rng, grid, 2)]
    return out


def _wander(rng: np.random.Generator, grid: FloorGrid, start_xy_m: np.ndarray) -> list[Waypoint]:
    """Meandering: spots 1.5-4.5 m apart, each in roughly the current heading (sd 50 deg)."""
    rows, cols = np.nonzero(grid.main_component())
    cells_xy_m = grid.centre_of(rows, cols)
    target_m = rng.uniform(12.0, 35.0)
    here = np.asarray(start_xy_m, dtype=float)
    heading = rng.uniform(-np.pi, np.pi)
    out: list[Waypoint] = []
    walked_m = 0.0
    while walked_m < target_m and len(out) < 20:
        d_xy = cells_xy_m - here
        dist_m = np.hypot(d_xy[:, 0], d_xy[:, 1])
        ok = (dist_m >= 1.5) & (dist_m <= 4.5)
        if not ok.any():
            ok = dist_m >= 0.5
        if not ok.any():
            break
        wish = heading + rng.normal(0.0, np.deg2rad(50.0))
        turn = np.abs(np.angle(np.exp(1j * (np.arctan2(d_xy[:, 1], d_xy[:, 0]) - wish))))
        turn = np.where(ok, turn + rng.uniform(0.0, 0.3, size=turn.size), np.inf)
        i = int(np.argmin(turn))
        heading = float(np.arctan2(d_xy[i, 1], d_xy[i, 0]))
        walked_m += float(dist_m[i])
        here = cells_xy_m[i] + rng.uniform(-0.04, 0.04, size=2)
        out.append(Waypoint(here, _pause_s(rng, 0.25)))
    return out


def plan_path(
    rng: np.random.Generator,
    behaviour: str,
    grid: FloorGrid,
    footprint: Polygon,
    pieces: list[Piece],
    start_xy_m: np.ndarray,
    end_xy_m: np.ndarray,
) -> tuple[list[np.ndarray], list[float]]:
    """Plan a walk from ``start_xy_m`` to ``end_xy_m``.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    behaviour : str
        ``tour``, ``visits`` or ``wander``.
    grid : FloorGrid
        Walkable grid of the furnished room.
    footprint : Polygon
        Room footprint.
    pieces : list of Piece
        Furniture.
    start_xy_m, end_xy_m : numpy.ndarray
        Exact ends of the walk (at a door or on the free floor).

    Returns
    -------
    (list of numpy.ndarray, list of float)
        Polyline legs (metres; the first starts at ``start_xy_m``, the last ends at ``end_xy_m``)
        and the pause in seconds at the end of each leg but the last.
    """
    if behaviour == "tour":
        middle = _tour(rng, grid, footprint, pieces, start_xy_m)
    elif behaviour == "visits":
        middle = _visits(rng, grid, pieces)
    elif behaviour == "wander":
        middle = _wander(rng, grid, start_xy_m)
    else:
        raise ValueError(f"unknown behaviour {behaviour!r}")
    penalty = WALL_PENALTY[behaviour]
    nodes = [grid.nearest_node(start_xy_m, penalty)]
    pauses: list[float] = []
    for wp in middle:
        node = grid.nearest_node(wp.xy_m, penalty)
        if node == nodes[-1]:
            if pauses:
                pauses[-1] = max(pauses[-1], wp.pause_s)
            continue
        nodes.append(node)
        pauses.append(wp.pause_s)
    end_node = grid.nearest_node(end_xy_m, penalty)
    if end_node != nodes[-1] or len(nodes) == 1:
        nodes.append(end_node)
    else:
        pauses.pop()
    legs = grid.paths(nodes, penalty)
    legs[0] = np.vstack([start_xy_m, legs[0]])
    legs[-1] = np.vstack([legs[-1], end_xy_m])
    return legs, pauses
