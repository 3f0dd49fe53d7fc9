"""One room, end to end: footprint, doors, furniture, walk, optional odometry errors.

Everything about room ``k`` comes from ``numpy.random.default_rng([seed, k])``. The behaviour
and the kind of each walk end are drawn first, so that they do not depend on how many room
drafts were thrown away. A draft is thrown away (and the next one drawn) when any step fails or
when the walk as written spans more than 15 m in x or y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon

from .doors import Door, sample_doors
from .furniture import Piece, sample_furniture
from .grid import FloorGrid
from .kinematics import smooth_path, timed_walk
from .noise import OdometryErrors, apply_errors, draw_errors
from .planner import BEHAVIOUR_PROBS, BEHAVIOURS, plan_path, random_free_point
from .rooms import sample_footprint

MAX_WALK_EXTENT_M = 15.0
SAME_DOOR_PROB = 0.4
ROOM_OFFSET_M = 5.0


@dataclass
class RoomSample:
    """A generated room and its walk.

    Attributes
    ----------
    name : str
        ``room-00042``.
    footprint : Polygon
        Interior space, counter-clockwise, room frame (metres).
    doors : list of Door
        Doors on the footprint boundary.
    pieces : list of Piece
        Furniture, clipped to the footprint.
    family : str
        ``1-rect``, ``2-rect`` or ``3-rect``.
    behaviour : str
        ``tour``, ``visits`` or ``wander``.
    door_ends : tuple of bool
        Whether the start / end of the walk lies at a door.
    end_doors : tuple of int
        Index of the door at the start / end (-1 for an end on the free floor).
    t_s : numpy.ndarray
        Sample times (seconds).
    true_xy_m : numpy.ndarray
        ``(n, 2)`` walk in the room frame, metres.
    walk_xy_m : numpy.ndarray
        ``(n, 2)`` walk as written (the room frame, or the odometry frame).
    errors : OdometryErrors or None
        The odometry errors applied, if any.
    cruise_mps : float
        Cruising speed of the walker.
    """

    name: str
    footprint: Polygon
    doors: list[Door]
    pieces: list[Piece]
    family: str
    behaviour: str
    door_ends: tuple[bool, bool]
    end_doors: tuple[int, int]
    t_s: np.ndarray
    true_xy_m: np.ndarray
    walk_xy_m: np.ndarray
    errors: OdometryErrors | None
    cruise_mps: float

    @property
    def ends_at_doors(self) -> int:
        """How many of the walk's two ends are at a door."""
        return int(sum(self.door_ends))

    @property
    def furniture_fraction(self) -> float:
        """Share of the floor covered by furniture."""
        return float(sum(p.polygon.area for p in self.pieces) / self.footprint.area)


def _door_end(rng: np.random.Generator, door: Door) -> np.ndarray:
    """A walk end at a door: 30-70 % across it, 0-0.5 m inside the room."""
    return door.point(float(rng.uniform(0.3, 0.7)), float(rng.uniform(0.0, 0.5)))


def _draft(
    rng: np.random.Generator, behaviour: str, door_ends: tuple[bool, bool], odometry: bool
) -> RoomSample | None:
    """One attempt at a room and its walk (``None`` when it has to be drawn again)."""
    footprint, n_rects = sample_footprint(rng)
    minx, miny, maxx, maxy = footprint.bounds
    dx_m = float(np.round(rng.uniform(-ROOM_OFFSET_M, ROOM_OFFSET_M) - 0.5 * (maxx - minx), 2))
    dy_m = float(np.round(rng.uniform(-ROOM_OFFSET_M, ROOM_OFFSET_M) - 0.5 * (maxy - miny), 2))
    footprint = affinity.translate(footprint, dx_m, dy_m)
    doors = sample_doors(rng, footprint)
    pieces = sample_furniture(rng, footprint, doors)
    grid = FloorGrid(footprint, doors, [p.polygon for p in pieces])
    entry = int(rng.integers(len(doors)))
    others = [i for i in range(len(doors)) if i != entry]
    exit_ = entry if not others or rng.random() < SAME_DOOR_PROB else int(rng.choice(others))
    end_doors = (entry if door_ends[0] else -1, exit_ if door_ends[1] else -1)
    ends = [_door_end(rng, doors[i]) if i >= 0 else random_free_point(rng, grid) for i in end_doors]
    legs, pauses = plan_path(rng, behaviour, grid, footprint, pieces, ends[0], ends[1])
    path_xy_m, marks = smooth_path(legs, pauses, grid, door_ends)
    if np.hypot(*np.diff(path_xy_m, axis=0).T).sum() < 2.0:
        return None
    t_s, true_xy_m, cruise_mps = timed_walk(rng, path_xy_m, marks, door_ends)
    errors = draw_errors(rng) if odometry else None
    walk_xy_m = apply_errors(rng, t_s, true_xy_m, errors) if errors else true_xy_m
    if np.any(np.ptp(walk_xy_m, axis=0) > MAX_WALK_EXTENT_M):
        return None
    return RoomSample(
        name="",
        footprint=footprint,
        doors=doors,
        pieces=pieces,
        family=f"{n_rects}-rect",
        behaviour=behaviour,
        door_ends=door_ends,
        end_doors=end_doors,
        t_s=t_s,
        true_xy_m=true_xy_m,
        walk_xy_m=walk_xy_m,
        errors=errors,
        cruise_mps=cruise_mps,
    )


def generate_room(
    seed: int, k: int, off_door_prob: float = 0.0, odometry: bool = False, max_drafts: int = 30
) -> RoomSample:
    """Generate room number ``k`` of a data set.

    Parameters
    ----------
    seed : int
        Data-set seed.
    k : int
        Room index (the room is named ``room-{k:05d}``).
    off_door_prob : float
        Probability, per walk end, that the end lies on the free floor instead of at a door.
    odometry : bool
        Whether to apply odometry-like errors to the walk as written.
    max_drafts : int
        Drafts tried before giving up.

    Returns
    -------
    RoomSample
        The room, its truth and its walk.
    """
    rng = np.random.default_rng([seed, k])
    behaviour = str(rng.choice(BEHAVIOURS, p=BEHAVIOUR_PROBS))
    door_ends = (bool(rng.random() >= off_door_prob), bool(rng.random() >= off_door_prob))
    for _ in range(max_drafts):
        try:
            sample = _draft(rng, behaviour, door_ends, odometry)
        except RuntimeError:
            continue
        if sample is not None:
            sample.name = f"room-{k:05d}"
            return sample
    raise RuntimeError(f"room {k} (seed {seed}): no valid draft in {max_drafts} tries")
