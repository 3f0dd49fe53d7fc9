"""Where a recorded walk really begins and ends: on the door line, a little inside, or mid-room.

The planners start and end a walk at the cell in front of a door (0.125 m inside on 0.25 m cells).
Real recordings vary: one starts the moment the walker steps through the door (on the door line),
another a few steps in, and a phone switched on mid-room starts away from any door.
:func:`vary_walk_ends` draws one of these habits for each end of a simulated walk, so that a network
trained on them learns no single habit (cascade v2, docs/benchmarks.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString

from w2m_core.errors import InvalidInputError
from w2m_core.params import UNIT, check_fields, check_range
from w2m_core.types import Walk

F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class WalkEndParams:
    """How the ends of a simulated walk vary (:func:`vary_walk_ends`).

    Attributes
    ----------
    door_reach_m : an end this close to a door line is a door end.
    door_line_prob : probability that a door end is moved onto the door line (the walker's first or
        last step is in the doorway).
    inset_range_m : otherwise, path length trimmed off a door end, metres (uniform): the end lies
        that much further inside than the planner's cell in front of the door.
    mid_room_prob : probability that an end, door end or not, is cut back into the room (the
        recording started late or stopped early).
    mid_room_trim_range_m : path length cut off such an end, metres (uniform).
    min_keep_m : an end is not trimmed when that would leave less path than this, metres.
    """

    door_reach_m: float = 0.4
    door_line_prob: float = 0.5
    inset_range_m: tuple[float, float] = (0.0, 0.4)
    mid_room_prob: float = 0.15
    mid_room_trim_range_m: tuple[float, float] = (1.0, 4.0)
    min_keep_m: float = 4.0

    def __post_init__(self) -> None:
        check_range("inset_range_m", self.inset_range_m, lo=0.0)
        check_range("mid_room_trim_range_m", self.mid_room_trim_range_m, lo=0.0)
        check_fields(self, {"door_line_prob": UNIT, "mid_room_prob": UNIT})
        if not (self.door_reach_m >= 0 and self.min_keep_m >= 0):
            raise InvalidInputError(
                f"door_reach_m={self.door_reach_m} and min_keep_m={self.min_keep_m} must be >= 0"
            )


def _arc_m(xy: F64) -> F64:
    out: F64 = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    return out


def _trim_start(walk: Walk, cut_m: float) -> Walk:
    """The walk without its first ``cut_m`` metres of path; times start at 0 again."""
    keep = _arc_m(walk.xy_m) >= cut_m
    t, xy = walk.t_s[keep], walk.xy_m[keep]
    return Walk(t - t[0], xy)


def _reverse(walk: Walk) -> Walk:
    return Walk(walk.t_s[-1] - walk.t_s[::-1], walk.xy_m[::-1])


def _step_onto(walk: Walk, target_m: F64, speed_mps: float = 0.8) -> Walk:
    """The walk with a straight first step from ``target_m`` to its first sample, at the walk's rate."""
    d = float(np.hypot(*(walk.xy_m[0] - target_m)))
    dt = float(np.median(np.diff(walk.t_s)))
    k = int(np.ceil(d / (speed_mps * dt)))
    if d < 1e-6 or k < 1:
        return walk
    u = np.arange(k)[:, None] / k
    head = target_m[None] + u * (walk.xy_m[0] - target_m)[None]
    t = np.r_[np.arange(k) * dt, walk.t_s + k * dt]
    return Walk(t, np.concatenate([head, walk.xy_m]))


def _vary_start(walk: Walk, doors: Sequence[LineString], rng: np.random.Generator, p: WalkEndParams) -> Walk:
    """One draw of the start's habit (see :func:`vary_walk_ends`)."""
    u_mid, u_line, u_len = rng.random(3)
    length_m = float(_arc_m(walk.xy_m)[-1])
    if u_mid < p.mid_room_prob:
        lo, hi = p.mid_room_trim_range_m
        cut = lo + u_len * (hi - lo)
        return _trim_start(walk, cut) if length_m - cut >= p.min_keep_m else walk
    if not doors:
        return walk
    start = shapely.points(*walk.xy_m[0])
    dist = shapely.distance(start, np.asarray(doors, dtype=object))
    k = int(np.argmin(dist))
    if dist[k] > p.door_reach_m:
        return walk
    if u_line < p.door_line_prob:
        foot = doors[k].interpolate(doors[k].project(start))
        return _step_onto(walk, np.array([foot.x, foot.y]))
    lo, hi = p.inset_range_m
    cut = lo + u_len * (hi - lo)
    return _trim_start(walk, cut) if length_m - cut >= p.min_keep_m else walk


def vary_walk_ends(
    walk: Walk,
    doors: Sequence[LineString],
    rng: np.random.Generator,
    params: WalkEndParams = WalkEndParams(),
) -> Walk:
    """A walk whose two ends follow one recording habit each, drawn independently.

    For each end: with ``params.mid_room_prob`` the end is cut back by a random length
    (``mid_room_trim_range_m``: a recording that starts late or stops early, away from any door);
    otherwise, when the end lies within ``door_reach_m`` of a door line, it is either moved onto the
    door line by a straight step (``door_line_prob``) or trimmed by a random ``inset_range_m``.
    Trims that would leave less than ``min_keep_m`` of path are skipped.

    Parameters
    ----------
    walk : a simulated walk, grid frame, metres.
    doors : the room's door lines, grid frame (:func:`w2m_core.grid.door_segments`).
    rng : random generator (three draws per end).
    params : the habits' probabilities and lengths.

    Returns
    -------
    The varied walk; times start at 0.

    Examples
    --------
    A walk that starts 0.125 m in front of a door on the line y = 0 and walks straight in, its start
    moved onto the door line (``door_line_prob=1``, no mid-room ends):

    >>> t = np.arange(60) * 0.1
    >>> w = Walk(t, np.c_[np.full(60, 1.0), 0.125 + 0.08 * np.arange(60)])
    >>> p = WalkEndParams(door_line_prob=1.0, mid_room_prob=0.0)
    >>> v = vary_walk_ends(w, [LineString([(0.5, 0.0), (1.5, 0.0)])], np.random.default_rng(0), p)
    >>> v.xy_m[0].tolist(), bool(np.allclose(v.xy_m[-1], w.xy_m[-1]))
    ([1.0, 0.0], True)
    """
    out = _vary_start(walk, doors, rng, params)
    return _reverse(_vary_start(_reverse(out), doors, rng, params))
