"""Doors: straight openings on the footprint's wall runs.

Rules (this generator's own):

* one, two or three doors with probabilities 0.50 / 0.35 / 0.15;
* width: 85 % from a normal law around 1.0 m (sd 6 cm), 15 % uniform on 0.8-1.2 m, always clipped
  to 0.8-1.2 m and rounded to 1 cm;
* a door lies inside one straight wall run, at least 0.15 m from both of its ends (never through
  a corner); 40 % of doors sit close to a corner (0.15-0.6 m from it), the rest anywhere on the run;
* two doors on the same run keep at least 0.6 m of wall between them, and the 1 m deep zones in
  front of two doors do not overlap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon

from .rooms import wall_edges

N_DOOR_CHOICES: tuple[int, ...] = (1, 2, 3)
N_DOOR_PROBS: tuple[float, ...] = (0.50, 0.35, 0.15)
MIN_WIDTH_M = 0.8
MAX_WIDTH_M = 1.2
CORNER_CLEARANCE_M = 0.15
MIN_DOOR_GAP_M = 0.6


@dataclass(frozen=True)
class Door:
    """One door: a segment on the footprint boundary.

    Attributes
    ----------
    start_xy_m, end_xy_m : numpy.ndarray
        Ends of the door segment, metres.
    inward_xy : numpy.ndarray
        Unit normal pointing into the room.
    edge_index : int
        Index of the wall run (as in :func:`rooms.wall_edges`) holding the door.
    """

    start_xy_m: np.ndarray
    end_xy_m: np.ndarray
    inward_xy: np.ndarray
    edge_index: int

    @property
    def width_m(self) -> float:
        """Door width in metres."""
        return float(np.hypot(*(self.end_xy_m - self.start_xy_m)))

    @property
    def along_xy(self) -> np.ndarray:
        """Unit vector from the start to the end of the door."""
        return np.asarray((self.end_xy_m - self.start_xy_m) / self.width_m, dtype=float)

    def line(self) -> LineString:
        """The door as a shapely segment."""
        return LineString([self.start_xy_m, self.end_xy_m])

    def point(self, along_frac: float, depth_m: float) -> np.ndarray:
        """Point at fraction ``along_frac`` of the door, ``depth_m`` into the room."""
        return self.start_xy_m + self.along_xy * (along_frac * self.width_m) + self.inward_xy * depth_m

    def zone(self, depth_m: float, side_margin_m: float = 0.0, shrink_m: float = 0.0) -> Polygon:
        """Rectangle in front of the door.

        Parameters
        ----------
        depth_m : float
            How far into the room the rectangle reaches.
        side_margin_m : float
            Extra width beyond each door jamb.
        shrink_m : float
            Width removed at each jamb (for a walking corridor narrower than the door).
        """
        a = self.start_xy_m + self.along_xy * (shrink_m - side_margin_m)
        b = self.end_xy_m - self.along_xy * (shrink_m - side_margin_m)
        return Polygon([a, b, b + self.inward_xy * depth_m, a + self.inward_xy * depth_m])


def _door_width_m(rng: np.random.Generator) -> float:
    """Draw a door width (mostly about 1 m)."""
    usual = rng.random() < 0.85
    width_m = rng.normal(1.0, 0.06) if usual else rng.uniform(MIN_WIDTH_M, MAX_WIDTH_M)
    return float(np.round(np.clip(width_m, MIN_WIDTH_M, MAX_WIDTH_M), 2))


def sample_doors(rng: np.random.Generator, footprint: Polygon, max_tries: int = 60) -> list[Door]:
    """Place one to three doors on the footprint's wall runs.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    footprint : Polygon
        Room footprint (counter-clockwise).
    max_tries : int
        Placement attempts per door.

    Returns
    -------
    list of Door
        At least one door; fewer than drawn when the walls cannot hold them all.
    """
    n_doors = int(rng.choice(N_DOOR_CHOICES, p=N_DOOR_PROBS))
    edges = wall_edges(footprint)
    lengths_m = np.array([np.hypot(*(p1 - p0)) for p0, p1 in edges])
    doors: list[Door] = []
    for _ in range(n_doors):
        for _ in range(max_tries):
            width_m = _door_width_m(rng)
            ok = lengths_m >= width_m + 2 * CORNER_CLEARANCE_M
            if not ok.any():
                continue
            weights = np.where(ok, lengths_m, 0.0)
            i = int(rng.choice(len(edges), p=weights / weights.sum()))
            p0, p1 = edges[i]
            along = (p1 - p0) / lengths_m[i]
            room_m = lengths_m[i] - width_m - 2 * CORNER_CLEARANCE_M
            if rng.random() < 0.4:
                offset_m = rng.uniform(0.0, min(0.45, room_m))
                if rng.random() < 0.5:
                    offset_m = room_m - offset_m
            else:
                offset_m = rng.uniform(0.0, room_m)
            start_m = float(np.round(CORNER_CLEARANCE_M + offset_m, 2))
            door = Door(
                start_xy_m=p0 + along * start_m,
                end_xy_m=p0 + along * (start_m + width_m),
                inward_xy=np.array([-along[1], along[0]]),
                edge_index=i,
            )
            if _compatible(door, doors):
                doors.append(door)
                break
    if not doors:
        raise RuntimeError("no door fits on this footprint")
    return doors


def _compatible(door: Door, doors: list[Door]) -> bool:
    """Whether a new door keeps its distance to the doors already placed."""
    zone = door.zone(1.0)
    for other in doors:
        if other.line().distance(door.line()) < MIN_DOOR_GAP_M:
            return False
        if other.zone(1.0).intersection(zone).area > 1e-6:
            return False
    return True
