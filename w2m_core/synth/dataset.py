"""Synthetic training and test samples: a room, its walks, their inputs and labels.

A sample is one room with ``walks_per_room`` simulated walks. Every sample is a pure function of
``(seed, index)``, so a data set is the same whatever the number of workers or the order of work.
Rooms are split by index (every tenth room to validation, the next to test), so splits never share a
room.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import Polygon

from w2m_core.errors import InvalidInputError
from w2m_core.grid import align_walk, door_segments, shift_grid, walk_idm
from w2m_core.params import GridParams
from w2m_core.synth.rooms import RoomFamily, RoomGenParams, generate_room
from w2m_core.synth.walks import (
    OdometryErrorParams,
    WalkEndParams,
    WalkSimParams,
    apply_odometry_error,
    draw_behaviour,
    simulate_walk,
    vary_walk_ends,
)
from w2m_core.types import Cell, FloorPlanGrid, Walk

Split = Literal["train", "val", "test"]
WalkNoise = Literal["simulated", "measured"]
SPLITS: tuple[Split, ...] = ("train", "val", "test")


def split_of(room_index: int) -> Split:
    """The split a room belongs to: 80 % train, 10 % validation (index % 10 == 8), 10 % test (== 9)."""
    r = room_index % 10
    return "val" if r == 8 else "test" if r == 9 else "train"


@dataclass(frozen=True, slots=True)
class SampleSpec:
    """What to generate.

    Attributes
    ----------
    family : room source (``simple``, ``complex`` or ``real``).
    seed : base seed; sample ``k`` uses ``np.random.default_rng([seed, k])``.
    walks_per_room : walks simulated in each room.
    noise : ``simulated`` (exact positions) or ``measured`` (the odometry-error model applied).
    ends : if set, each walk's two ends follow a drawn recording habit (on the door line, further
        inside, or mid-room: :func:`w2m_core.synth.walks.vary_walk_ends`), drawn from a generator of
        their own (``[seed, index, attempt, 1]``), so the rooms and paths are those of ``ends=None``;
        ``None`` (the default) keeps the planners' ends, the cell in front of a door.
    """

    family: RoomFamily = "complex"
    seed: int = 0
    walks_per_room: int = 1
    noise: WalkNoise = "simulated"
    grid: GridParams = GridParams()
    room: RoomGenParams = RoomGenParams()
    walk: WalkSimParams = WalkSimParams()
    odometry: OdometryErrorParams = OdometryErrorParams()
    ends: WalkEndParams | None = None

    def __post_init__(self) -> None:
        if self.walks_per_room < 1:
            raise InvalidInputError(f"walks_per_room={self.walks_per_room}; it must be >= 1")
        if self.noise not in ("simulated", "measured"):
            raise InvalidInputError(f"noise={self.noise!r}; use 'simulated' or 'measured'")


@dataclass(frozen=True, slots=True, eq=False)
class Sample:
    """One room and its walks, centred on the first walk.

    Attributes
    ----------
    index : the sample (and room) index in its data set.
    grid : ground-truth labels, grid frame.
    walks : the walks in the grid frame; for ``measured`` noise they carry odometry errors, so
        they only approximately match ``grid``.
    idm : (w, n, n) float32, the inverse-distance map of each walk.
    behaviours : each walk's behaviour (``tour``, ``visits``, ``wander``); empty when not known (data
        sets written before it was recorded).
    """

    index: int
    grid: FloorPlanGrid
    walks: tuple[Walk, ...]
    idm: NDArray[np.float32]
    behaviours: tuple[str, ...] = ()

    @property
    def split(self) -> Split:
        """The split of this sample's room."""
        return split_of(self.index)


def make_sample(index: int, spec: SampleSpec, footprints: Sequence[Polygon] | None = None) -> Sample:
    """Generate sample ``index`` of the data set described by ``spec``.

    The room is generated in the grid frame, walks are simulated through it, then room and walks are
    moved by whole cells so that the first walk's bounding box is as close to the grid centre as the
    room allows (inference centres a walk the same way). A draw that fails (a walk drifting out of the
    grid, say) is replaced by the next draw of the same sample, so the result stays deterministic.
    """
    last: InvalidInputError | None = None
    for attempt in range(_MAX_ATTEMPTS):
        rng = np.random.default_rng([spec.seed, index, attempt])
        ends_rng = np.random.default_rng([spec.seed, index, attempt, 1])
        try:
            return _make_sample(index, spec, rng, footprints, ends_rng)
        except InvalidInputError as exc:  # a draw that cannot be placed: draw again, deterministically
            last = exc
    raise InvalidInputError(f"sample {index}: no valid draw in {_MAX_ATTEMPTS} attempts ({last})")


_MAX_ATTEMPTS = 8


def make_sample_with_long_walks(
    index: int, spec: SampleSpec, min_duration_s: float, footprints: Sequence[Polygon] | None = None
) -> Sample:
    """Sample ``index``, or the first of ``index + 1000 j`` (j = 1, 2, ...) with long enough walks.

    Every walk of the sample returned lasts at least ``min_duration_s`` seconds. For demos and tests that hand the walks to ingestion, which rejects walks too short to be walks
    (a few simulated visits last only seconds). Deterministic like :func:`make_sample`.
    """
    for j in range(_MAX_ATTEMPTS * 8):
        s = make_sample(index + 1000 * j, spec, footprints)
        if all(w.duration_s >= min_duration_s for w in s.walks):
            return s
    raise InvalidInputError(f"sample {index}: no draw with walks of at least {min_duration_s} s")


def _make_sample(
    index: int,
    spec: SampleSpec,
    rng: np.random.Generator,
    footprints: Sequence[Polygon] | None,
    ends_rng: np.random.Generator,
) -> Sample:
    room = generate_room(rng, spec.family, spec.grid, spec.room, footprints=footprints)
    behaviours, walks = [], []
    for _ in range(spec.walks_per_room):  # the behaviour is drawn first, as simulate_walk draws it
        behaviours.append(draw_behaviour(rng, spec.walk))
        walks.append(simulate_walk(room, rng, behaviours[-1], spec.walk))
    if spec.ends is not None:
        doors = door_segments(room)
        walks = [vary_walk_ends(w, doors, ends_rng, spec.ends) for w in walks]
    if spec.noise == "measured":
        walks = [apply_odometry_error(w, rng, spec.odometry) for w in walks]
    c = spec.grid.cell_size_m
    _, tf = align_walk(walks[0], spec.grid, rotation_rad=0.0)
    shift = np.asarray(tf.pivot_to_m) - np.asarray(tf.pivot_from_m)
    dj, di = (int(v) for v in np.round(shift / c))
    di, dj = _clamp_shift(room, di, dj)
    room = shift_grid(room, di, dj)
    offset = np.array([dj * c, di * c])
    moved = tuple(Walk(w.t_s, w.xy_m + offset) for w in walks)
    idm = np.stack([walk_idm(w, spec.grid) for w in moved]).astype(np.float32)
    return Sample(index, room, moved, idm, tuple(behaviours))


def _clamp_shift(room: FloorPlanGrid, di: int, dj: int) -> tuple[int, int]:
    """Limit a shift so the room stays inside the grid."""
    n = room.n_cells
    rows, cols = np.nonzero(room.cells != Cell.OUT)
    di = int(np.clip(di, -rows.min(), n - 1 - rows.max()))
    dj = int(np.clip(dj, -cols.min(), n - 1 - cols.max()))
    return di, dj
