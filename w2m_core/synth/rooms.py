"""Synthetic Manhattan single rooms on the floor-plan grid: footprint, doors and furniture.

The generator stands in for the training data of the paper (Sec. 3.2): ``simple`` rooms mimic the
LIFULL HOME'S rooms used to pre-train the footprint network (plain shapes, mostly rectangles and L,
little furniture; mean area about 9.5 m2, mean bounding-box diagonal about 4.3 m), ``complex``
rooms mimic the Matterport3D rooms (L, T, U, Z shapes, notches and closets, more furniture; mean
area about 14 m2, mean diagonal about 6 m), and ``real`` rooms take their footprint from given
polygons (for instance :func:`w2m_core.synth.real_footprints.load_ilc_footprints`) and get doors and
furniture from the same logic.

Every room satisfies, by construction and by check:

- the footprint is one 4-connected component without holes, every wall side and every row and
  column run of interior cells is at least ``min_side_m`` long, and the room keeps a margin of
  free cells to the grid border;
- one to three doors of 3 to 5 segments (0.75 to 1.25 m) on straight wall runs, at least one
  segment from a corner, never touching each other;
- furniture blocks (beds, wardrobes, desks, tables, sofas ...) against walls or as islands, never
  in the clearance in front of a door, covering a fraction of the interior inside the family's range;
  the free space stays 4-connected, holds every door's inside cells and has no new slivers thinner
  than ``min_passage_m``.

All draws come from the ``numpy.random.Generator`` passed in, so the same seed gives the same room.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sections 3.1, 3.2 and 6.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely.geometry import Polygon

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import FOUR_CONNECTED, make_grid
from w2m_core.params import GridParams
from w2m_core.types import Cell, FloorPlanGrid

__all__ = [
    "FURNITURE_CATALOGUE",
    "ROOM_SHAPES",
    "FamilyParams",
    "FurnitureKind",
    "RoomFamily",
    "RoomGenParams",
    "RoomShape",
    "RoomStats",
    "furnish_footprint",
    "generate_room",
    "generate_shape",
    "room_mask_is_valid",
    "room_stats",
    "shortest_side_cells",
]

RoomFamily = Literal["simple", "complex", "real"]
RoomShape = Literal["rect", "L", "T", "U", "Z", "notch", "closet"]
ROOM_FAMILIES: tuple[RoomFamily, ...] = get_args(RoomFamily)
ROOM_SHAPES: tuple[RoomShape, ...] = get_args(RoomShape)

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


# --------------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class FurnitureKind:
    """One kind of furniture block, sizes in metres.

    Attributes
    ----------
    name : what it is ("bed", "wardrobe" ...).
    length_range_m : (min, max) side along the wall it stands against (its width for a bed).
    depth_range_m : (min, max) side away from that wall (its length for a bed).
    wall_prob : probability that it stands against a wall; otherwise it is an island.
    """

    name: str
    length_range_m: tuple[float, float]
    depth_range_m: tuple[float, float]
    wall_prob: float

    def __post_init__(self) -> None:
        for label, (lo, hi) in (
            ("length_range_m", self.length_range_m),
            ("depth_range_m", self.depth_range_m),
        ):
            if not 0 < lo <= hi:
                raise InvalidInputError(f"{self.name}: {label}={(lo, hi)}; use 0 < min <= max")
        if not 0.0 <= self.wall_prob <= 1.0:
            raise InvalidInputError(f"{self.name}: wall_prob={self.wall_prob}; it must lie in [0, 1]")


FURNITURE_CATALOGUE: tuple[FurnitureKind, ...] = (
    FurnitureKind("bed", (0.9, 1.8), (1.9, 2.1), 0.95),
    FurnitureKind("wardrobe", (0.8, 2.4), (0.55, 0.65), 1.0),
    FurnitureKind("desk", (1.0, 1.6), (0.6, 0.8), 0.9),
    FurnitureKind("table", (0.8, 1.8), (0.8, 1.0), 0.25),
    FurnitureKind("sofa", (1.5, 2.4), (0.8, 1.0), 0.75),
    FurnitureKind("shelf", (0.6, 1.5), (0.3, 0.45), 1.0),
    FurnitureKind("armchair", (0.7, 0.9), (0.7, 0.9), 0.5),
    FurnitureKind("cabinet", (0.4, 0.6), (0.4, 0.6), 1.0),
    FurnitureKind("counter", (1.2, 3.0), (0.6, 0.65), 1.0),
)
"""The furniture kinds, in the order of :attr:`FamilyParams.furniture_weights`."""


def _check_range(name: str, r: tuple[float, float], lo: float = 0.0, hi: float = math.inf) -> None:
    if len(r) != 2 or not lo <= r[0] <= r[1] <= hi:
        raise InvalidInputError(f"{name}={r}; use {lo} <= min <= max <= {hi}")


def _check_weights(name: str, w: tuple[float, ...], n: int) -> None:
    if len(w) != n:
        raise InvalidInputError(f"{name} has {len(w)} weights, expected {n}")
    if any(x < 0 for x in w) or not sum(w) > 0:
        raise InvalidInputError(f"{name}={w}; weights must be >= 0 with a positive sum")


@dataclass(frozen=True, slots=True)
class FamilyParams:
    """The knobs of one room family.

    Attributes
    ----------
    bbox_area_median_m2 : median area of the drawn bounding box, m2 (log-normal; the carved shape is
        smaller, so this sits above the family's mean room area).
    bbox_area_sigma_log : standard deviation of the log of the bounding-box area.
    bbox_area_range_m2 : (min, max) clip of the bounding-box area, m2.
    area_range_m2 : (min, max) floor area of the final room, m2; draws outside are redrawn.
    aspect_max : largest long-side / short-side ratio of the bounding box (log-uniform in [1, max]).
    min_bbox_side_m : shortest side of the bounding box, metres.
    shape_weights : relative frequency of each of :data:`ROOM_SHAPES` (rect, L, T, U, Z, notch, closet).
    extra_feature_prob : probability of one more notch cut into the drawn shape.
    n_doors_weights : relative frequency of one, two and three doors.
    furniture_fraction_range : (min, max) fraction of the interior cells covered by furniture.
    furniture_weights : relative frequency of each kind of :data:`FURNITURE_CATALOGUE`.
    """

    bbox_area_median_m2: float
    bbox_area_sigma_log: float
    bbox_area_range_m2: tuple[float, float]
    area_range_m2: tuple[float, float]
    aspect_max: float
    min_bbox_side_m: float
    shape_weights: tuple[float, ...]
    extra_feature_prob: float
    n_doors_weights: tuple[float, float, float]
    furniture_fraction_range: tuple[float, float]
    furniture_weights: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.bbox_area_median_m2 > 0:
            raise InvalidInputError(f"bbox_area_median_m2={self.bbox_area_median_m2}; it must be positive")
        if not self.bbox_area_sigma_log >= 0:
            raise InvalidInputError(f"bbox_area_sigma_log={self.bbox_area_sigma_log}; it must be >= 0")
        _check_range("bbox_area_range_m2", self.bbox_area_range_m2, lo=1e-9)
        _check_range("area_range_m2", self.area_range_m2, lo=0.0)
        if not self.aspect_max >= 1.0:
            raise InvalidInputError(f"aspect_max={self.aspect_max}; it must be >= 1")
        if not self.min_bbox_side_m > 0:
            raise InvalidInputError(f"min_bbox_side_m={self.min_bbox_side_m}; it must be positive")
        _check_weights("shape_weights", self.shape_weights, len(ROOM_SHAPES))
        if not 0.0 <= self.extra_feature_prob <= 1.0:
            raise InvalidInputError(f"extra_feature_prob={self.extra_feature_prob}; it must lie in [0, 1]")
        _check_weights("n_doors_weights", self.n_doors_weights, 3)
        _check_range("furniture_fraction_range", self.furniture_fraction_range, lo=0.0, hi=0.9)
        _check_weights("furniture_weights", self.furniture_weights, len(FURNITURE_CATALOGUE))


SIMPLE_FAMILY = FamilyParams(
    bbox_area_median_m2=9.15,
    bbox_area_sigma_log=0.6,
    bbox_area_range_m2=(3.5, 28.0),
    area_range_m2=(3.0, 26.0),
    aspect_max=1.2,
    min_bbox_side_m=1.5,
    shape_weights=(0.75, 0.21, 0.0, 0.0, 0.0, 0.02, 0.02),
    extra_feature_prob=0.0,
    n_doors_weights=(0.6, 0.3, 0.1),
    furniture_fraction_range=(0.10, 0.20),
    furniture_weights=(1.0, 1.0, 0.6, 0.4, 0.4, 0.6, 0.3, 0.6, 0.3),
)
"""LIFULL-like rooms (paper Table 1: mean area 9.5 m2, mean diagonal 4.3 m)."""

COMPLEX_FAMILY = FamilyParams(
    bbox_area_median_m2=16.7,
    bbox_area_sigma_log=0.5,
    bbox_area_range_m2=(4.0, 52.0),
    area_range_m2=(4.0, 40.0),
    aspect_max=2.0,
    min_bbox_side_m=1.5,
    shape_weights=(0.2, 0.22, 0.12, 0.12, 0.12, 0.11, 0.11),
    extra_feature_prob=0.3,
    n_doors_weights=(0.45, 0.35, 0.2),
    furniture_fraction_range=(0.10, 0.35),
    furniture_weights=(0.8, 1.0, 0.8, 0.8, 0.8, 0.8, 0.6, 0.6, 0.5),
)
"""Matterport-like rooms (paper Table 1: mean area 14.2 m2, mean diagonal 6.1 m)."""

REAL_FAMILY = FamilyParams(
    bbox_area_median_m2=15.0,
    bbox_area_sigma_log=0.5,
    bbox_area_range_m2=(1e-3, 1e4),
    area_range_m2=(0.0, 1e4),
    aspect_max=100.0,
    min_bbox_side_m=0.25,
    shape_weights=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    extra_feature_prob=0.0,
    n_doors_weights=(0.45, 0.35, 0.2),
    furniture_fraction_range=(0.10, 0.35),
    furniture_weights=(0.5, 1.0, 0.8, 1.0, 0.8, 1.0, 0.8, 0.8, 0.8),
)
"""Doors and furniture for real footprints (the size and shape knobs are not used)."""


@dataclass(frozen=True, slots=True)
class RoomGenParams:
    """Parameters of the room generator; lengths in metres, converted to cells of the grid.

    Attributes
    ----------
    door_width_range_m : (min, max) door width; widths are whole segments (3 to 5 at 0.25 m).
    door_corner_gap_m : straight wall kept between a door and the nearest corner.
    door_spacing_m : wall kept between two doors on the same wall.
    door_clearance_depth_m : depth of the free zone in front of (inside) each door.
    min_side_m : shortest wall side and shortest row / column run of the footprint.
    margin_cells : free cells between the room and the grid border (the larger of this and
        ``GridParams.margin_cells`` is used).
    min_passage_m : furniture never leaves a free sliver thinner than this.
    island_gap_m : free space around a free-standing (island) piece of furniture.
    max_furniture_attempts : piece draws per furnishing try.
    max_retries : tries of a whole draw (shape, doors, furniture) before giving up with an error.
    real_random_rotation : turn a real footprint by a random multiple of 90 degrees.
    real_random_mirror : mirror a real footprint with probability 1/2.
    simple, complex, real : the knobs of each family.
    """

    door_width_range_m: tuple[float, float] = (0.75, 1.25)
    door_corner_gap_m: float = 0.25
    door_spacing_m: float = 0.25
    door_clearance_depth_m: float = 1.0
    min_side_m: float = 1.0
    margin_cells: int = 2
    min_passage_m: float = 0.5
    island_gap_m: float = 0.5
    max_furniture_attempts: int = 60
    max_retries: int = 50
    real_random_rotation: bool = True
    real_random_mirror: bool = True
    simple: FamilyParams = field(default=SIMPLE_FAMILY)
    complex: FamilyParams = field(default=COMPLEX_FAMILY)
    real: FamilyParams = field(default=REAL_FAMILY)

    def __post_init__(self) -> None:
        _check_range("door_width_range_m", self.door_width_range_m, lo=1e-9)
        for name in ("door_corner_gap_m", "door_spacing_m", "door_clearance_depth_m", "island_gap_m"):
            if not getattr(self, name) >= 0:
                raise InvalidInputError(f"{name}={getattr(self, name)}; it must be >= 0")
        if not self.min_side_m > 0:
            raise InvalidInputError(f"min_side_m={self.min_side_m}; it must be positive")
        if not self.min_passage_m >= 0:
            raise InvalidInputError(f"min_passage_m={self.min_passage_m}; it must be >= 0")
        if self.margin_cells < 0:
            raise InvalidInputError(f"margin_cells={self.margin_cells}; it must be >= 0")
        if self.max_furniture_attempts < 1 or self.max_retries < 1:
            raise InvalidInputError("max_furniture_attempts and max_retries must be >= 1")

    def family_params(self, family: RoomFamily) -> FamilyParams:
        """The knobs of ``family``."""
        if family not in ROOM_FAMILIES:
            raise InvalidInputError(f"family={family!r}; use one of {ROOM_FAMILIES}")
        fam: FamilyParams = getattr(self, family)
        return fam


@dataclass(frozen=True, slots=True)
class _Cells:
    """RoomGenParams lengths converted to whole cells of one grid."""

    cell_size_m: float
    door_min: int
    door_max: int
    corner_gap: int
    spacing: int
    clearance: int
    min_side: int
    passage: int
    island_gap: int

    @staticmethod
    def of(params: RoomGenParams, cell_size_m: float) -> _Cells:
        def cells(x_m: float) -> int:
            return round(x_m / cell_size_m + 1e-9)

        door_min = max(1, math.ceil(params.door_width_range_m[0] / cell_size_m - 1e-9))
        door_max = max(door_min, math.floor(params.door_width_range_m[1] / cell_size_m + 1e-9))
        return _Cells(
            cell_size_m=cell_size_m,
            door_min=door_min,
            door_max=door_max,
            corner_gap=cells(params.door_corner_gap_m),
            spacing=cells(params.door_spacing_m),
            clearance=cells(params.door_clearance_depth_m),
            min_side=max(1, math.ceil(params.min_side_m / cell_size_m - 1e-9)),
            passage=cells(params.min_passage_m),
            island_gap=cells(params.island_gap_m),
        )


# --------------------------------------------------------------------------------------------------
# Run lengths, shape checks
# --------------------------------------------------------------------------------------------------


def _runs(a: BoolArray) -> tuple[IntArray, IntArray, IntArray]:
    """Maximal runs of True along axis 1 of a 2-D mask: (row, start, stop), stop exclusive."""
    pad = np.zeros((a.shape[0], a.shape[1] + 2), dtype=np.int8)
    pad[:, 1:-1] = a
    d = np.diff(pad, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, stops = np.nonzero(d == -1)
    return rows.astype(np.int64), starts.astype(np.int64), stops.astype(np.int64)


def _pad1(mask: NDArray[np.bool_]) -> BoolArray:
    """The mask with one row / column of False all around."""
    m = np.asarray(mask, dtype=bool)
    out = np.zeros((m.shape[0] + 2, m.shape[1] + 2), dtype=bool)
    out[1:-1, 1:-1] = m
    return out


def shortest_side_cells(mask: NDArray[np.bool_]) -> int:
    """The shortest wall side or row / column run of a footprint mask, in cells.

    A wall side is a maximal straight run of boundary segments with the interior on the same side
    (an edge of the footprint polygon); a run is a maximal run of interior cells in one row or column.

    Parameters
    ----------
    mask : (h, w) bool, the interior cells.

    Returns
    -------
    int, 0 for an empty mask.

    Examples
    --------
    >>> import numpy as np
    >>> m = np.ones((6, 8), bool); m[3:, 4:] = False     # an L: arms 3 and 4 cells thick
    >>> shortest_side_cells(m)
    3
    """
    p = _pad1(mask)
    if not p.any():
        return 0
    lengths = []
    for b in (p, p.T, p[1:] & ~p[:-1], p[:-1] & ~p[1:], (p[:, 1:] & ~p[:, :-1]).T, (p[:, :-1] & ~p[:, 1:]).T):
        _, s, e = _runs(b)
        if s.size:
            lengths.append(int((e - s).min()))
    return min(lengths)


def room_mask_is_valid(mask: NDArray[np.bool_], min_side_cells: int = 4) -> bool:
    """Whether a mask is a valid single-room footprint.

    Valid means: non-empty, one 4-connected component, no holes, no two cells touching only at a
    corner across outside cells (the outline is a simple polygon) and every wall side and row /
    column run at least ``min_side_cells`` long.

    Parameters
    ----------
    mask : (h, w) bool, the interior cells.
    min_side_cells : shortest allowed side, cells.

    Examples
    --------
    >>> import numpy as np
    >>> room_mask_is_valid(np.ones((4, 5), bool)), room_mask_is_valid(np.ones((3, 5), bool))
    (True, False)
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2 or not m.any():
        return False
    _, n = ndimage.label(m, structure=FOUR_CONNECTED)
    if n != 1:
        return False
    p = _pad1(m)
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    if np.any((a & d & ~b & ~c) | (b & c & ~a & ~d)):
        return False
    if not np.array_equal(ndimage.binary_fill_holes(m, structure=FOUR_CONNECTED), m):
        return False
    return shortest_side_cells(m) >= min_side_cells


# --------------------------------------------------------------------------------------------------
# Footprint shapes
# --------------------------------------------------------------------------------------------------


def _shape_min_dims(shape: RoomShape, s: int) -> tuple[int, int]:
    """(width, height) in cells of the smallest bounding box of ``shape`` in its canonical pose."""
    return {
        "rect": (s, s),
        "L": (2 * s, 2 * s),
        "T": (3 * s, 2 * s),
        "U": (3 * s, 2 * s),
        "Z": (3 * s, 2 * s + 1),
        "notch": (3 * s, 2 * s),
        "closet": (2 * s, 2 * s),
    }[shape]


def _ri(rng: np.random.Generator, lo: int, hi: int) -> int:
    """An integer uniform in [lo, hi] (inclusive); ``lo`` when the range is empty."""
    return lo if hi <= lo else int(rng.integers(lo, hi + 1))


def _canonical_shape(rng: np.random.Generator, shape: RoomShape, w: int, h: int, s: int) -> BoolArray:
    """``shape`` in its canonical pose (cuts at the top / right), mask of shape (h, w), rows = y."""
    m = np.ones((h, w), dtype=bool)
    if shape == "L":
        cw, ch = _ri(rng, s, w - s), _ri(rng, s, h - s)
        m[h - ch :, w - cw :] = False
    elif shape == "T":
        tb = _ri(rng, s, h - s)  # bar thickness (the bar runs along the top)
        ws = _ri(rng, s, w - 2 * s)  # stem width
        left = _ri(rng, s, w - s - ws)
        m[: h - tb, :left] = False
        m[: h - tb, left + ws :] = False
    elif shape == "U":
        wn = _ri(rng, s, w - 2 * s)
        left = _ri(rng, s, w - s - wn)
        dn = _ri(rng, max(s, h // 2), h - s)
        m[h - dn :, left : left + wn] = False
    elif shape == "Z":
        a1 = _ri(rng, s, w - 2 * s)
        a2 = _ri(rng, s, w - s - a1)
        b1 = _ri(rng, s + 1, h - s)
        b2 = _ri(rng, max(s, h - b1 + 1), h - s)
        m[h - b1 :, :a1] = False
        m[:b2, w - a2 :] = False
    elif shape == "notch":
        wn = _ri(rng, s, min(w - 2 * s, 2 * s + 2))
        left = _ri(rng, s, w - s - wn)
        dn = _ri(rng, s, min(h - s, s + 2))
        m[h - dn :, left : left + wn] = False
    elif shape == "closet":
        dc = _ri(rng, s, min(h - s, s + 2))
        wc = _ri(rng, s, min(w - s, 2 * s + 2))
        offsets = [0, w - wc, *range(s, w - wc - s + 1)]
        left = offsets[int(rng.integers(len(offsets)))]
        m[h - dc :, :] = False
        m[h - dc :, left : left + wc] = True
    return m


def _dihedral(m: BoolArray, k_rot90: int, flip: bool) -> BoolArray:
    out = np.rot90(m, k_rot90)
    return np.ascontiguousarray(out[:, ::-1] if flip else out)


def generate_shape(
    rng: np.random.Generator,
    shape: RoomShape,
    width_cells: int,
    height_cells: int,
    min_side_cells: int = 4,
    max_tries: int = 20,
) -> NDArray[np.bool_]:
    """A random footprint of a named Manhattan shape filling a ``height x width`` bounding box.

    Parameters
    ----------
    rng : random generator (all draws come from it).
    shape : "rect", "L", "T", "U", "Z", "notch" (a small rectangular cut in one side) or "closet"
        (a small rectangle protruding from one side).
    width_cells, height_cells : bounding box, cells (columns, rows).
    min_side_cells : shortest wall side and row / column run, cells.
    max_tries : redraws of the cut sizes before giving up.

    Returns
    -------
    (height_cells, width_cells) bool, rows along y; the shape touches all four sides of the box and
    is in a random orientation (rotation by a multiple of 90 degrees and mirror) that fits the box.

    Raises
    ------
    InvalidInputError
        If the box is too small for the shape (for example an L needs ``2 s x 2 s`` cells).
    """
    if shape not in ROOM_SHAPES:
        raise InvalidInputError(f"shape={shape!r}; use one of {ROOM_SHAPES}")
    s, w, h = int(min_side_cells), int(width_cells), int(height_cells)
    if s < 1:
        raise InvalidInputError(f"min_side_cells={min_side_cells}; it must be >= 1")
    mw, mh = _shape_min_dims(shape, s)
    poses = [k for k, (cw, ch) in enumerate(((w, h), (h, w))) if cw >= mw and ch >= mh]
    if not poses:
        raise InvalidInputError(
            f"a {width_cells} x {height_cells} cell box is too small for a {shape!r} room with sides of "
            f"{s} cells; it needs at least {mw} x {mh} (or {mh} x {mw})"
        )
    for _ in range(max_tries):
        swap = poses[int(rng.integers(len(poses)))]
        cw, ch = (h, w) if swap else (w, h)
        m = _canonical_shape(rng, shape, cw, ch, s)
        k = 2 * int(rng.integers(2)) + swap  # odd quarter turns swap the box's sides
        out = _dihedral(m, k, bool(rng.integers(2)))
        if room_mask_is_valid(out, s):
            return out
    raise InvalidInputError(
        f"could not draw a valid {shape!r} room in a {w} x {h} box after {max_tries} tries"
    )


def _add_notch(rng: np.random.Generator, m: BoolArray, s: int) -> BoolArray:
    """Cut one more small rectangular notch into a side of the bounding box, if that stays valid."""
    h, w = m.shape
    for _ in range(4):
        out = m.copy()
        side = int(rng.integers(4))
        along, across = (w, h) if side < 2 else (h, w)
        if along < 3 * s or across < 2 * s:
            continue
        wn = _ri(rng, s, min(along - 2 * s, 2 * s + 2))
        dn = _ri(rng, s, min(across - s, s + 2))
        o = _ri(rng, 0, along - wn)
        if side == 0:
            out[h - dn :, o : o + wn] = False
        elif side == 1:
            out[:dn, o : o + wn] = False
        elif side == 2:
            out[o : o + wn, w - dn :] = False
        else:
            out[o : o + wn, :dn] = False
        if room_mask_is_valid(out, s):
            return out
    return m


def _draw_synthetic_mask(
    rng: np.random.Generator,
    fam: FamilyParams,
    cells: _Cells,
    max_side_cells: int,
    shape: RoomShape | None,
) -> BoolArray | None:
    """A footprint mask of the family's size distribution (bounding-box sized), or None to redraw."""
    c, s = cells.cell_size_m, cells.min_side
    lo_a, hi_a = fam.bbox_area_range_m2
    area_m2 = float(
        np.clip(
            fam.bbox_area_median_m2 * math.exp(fam.bbox_area_sigma_log * rng.standard_normal()), lo_a, hi_a
        )
    )
    aspect = math.exp(rng.uniform(0.0, math.log(fam.aspect_max)))
    w_m, h_m = math.sqrt(area_m2 * aspect), math.sqrt(area_m2 / aspect)
    if rng.random() < 0.5:
        w_m, h_m = h_m, w_m
    min_box = max(s, math.ceil(fam.min_bbox_side_m / c - 1e-9))
    w = int(np.clip(round(w_m / c), min_box, max_side_cells))
    h = int(np.clip(round(h_m / c), min_box, max_side_cells))
    if shape is None:
        weights = np.array(fam.shape_weights, dtype=np.float64)
        for k, name in enumerate(ROOM_SHAPES):
            mw, mh = _shape_min_dims(name, s)
            if not ((w >= mw and h >= mh) or (h >= mw and w >= mh)):
                weights[k] = 0.0
        if not weights.sum() > 0:
            return None
        chosen: RoomShape = ROOM_SHAPES[int(rng.choice(len(ROOM_SHAPES), p=weights / weights.sum()))]
    else:
        chosen = shape
        mw, mh = _shape_min_dims(shape, s)
        if mw > max_side_cells or mh > max_side_cells:
            raise InvalidInputError(
                f"a {shape!r} room needs a {mw} x {mh} cell box; the grid allows {max_side_cells}"
            )
        if not ((w >= mw and h >= mh) or (h >= mw and w >= mh)):
            w, h = (max(w, mw), max(h, mh)) if w >= h else (max(w, mh), max(h, mw))
    try:
        m = generate_shape(rng, chosen, w, h, s)
    except InvalidInputError:
        return None
    if fam.extra_feature_prob > 0 and rng.random() < fam.extra_feature_prob:
        m = _add_notch(rng, m, s)
    area = float(m.sum()) * c * c
    if not fam.area_range_m2[0] <= area <= fam.area_range_m2[1]:
        return None
    return m


def _footprint_to_mask(poly: Polygon, cell_size_m: float) -> BoolArray:
    """Rasterise a metric polygon on cells of its own bounding box (cell centres inside)."""
    minx, miny, maxx, maxy = poly.bounds
    w = max(1, round((maxx - minx) / cell_size_m))
    h = max(1, round((maxy - miny) / cell_size_m))
    xs = minx + (np.arange(w) + 0.5) * cell_size_m
    ys = miny + (np.arange(h) + 0.5) * cell_size_m
    xx, yy = np.meshgrid(xs, ys)
    return np.asarray(shapely.contains_xy(poly, xx, yy), dtype=bool)


def _largest(mask: BoolArray) -> BoolArray:
    labels, n = ndimage.label(mask, structure=FOUR_CONNECTED)
    if n <= 1:
        return mask
    sizes = np.bincount(labels.ravel())[1:]
    return np.asarray(labels == int(np.argmax(sizes)) + 1)


def _crop(mask: BoolArray) -> BoolArray:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]


def _draw_real_mask(
    rng: np.random.Generator,
    footprints: Sequence[Polygon],
    params: RoomGenParams,
    cell_size_m: float,
    max_side_cells: int,
) -> BoolArray | None:
    poly = footprints[int(rng.integers(len(footprints)))]
    if not isinstance(poly, Polygon) or poly.is_empty:
        return None
    m = _largest(_footprint_to_mask(poly, cell_size_m))
    if not m.any():
        return None
    m = _crop(m)
    k = int(rng.integers(4)) if params.real_random_rotation else 0
    flip = bool(rng.integers(2)) if params.real_random_mirror else False
    m = _dihedral(m, k, flip)
    if max(m.shape) > max_side_cells:
        return None
    return m


# --------------------------------------------------------------------------------------------------
# Doors and furniture
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Edges:
    """Straight wall runs of a padded crop: orientation (0 = horizontal), line, start, stop, inward."""

    orient: IntArray
    line: IntArray
    start: IntArray
    stop: IntArray
    inward: IntArray


def _wall_edges(p: BoolArray) -> _Edges:
    parts: list[tuple[int, int, IntArray, IntArray, IntArray]] = []
    for orient, inward, b in (
        (0, +1, p[1:] & ~p[:-1]),  # interior above horizontal line i + 1
        (0, -1, p[:-1] & ~p[1:]),
        (1, +1, (p[:, 1:] & ~p[:, :-1]).T),  # interior right of vertical line j + 1
        (1, -1, (p[:, :-1] & ~p[:, 1:]).T),
    ):
        rows, s, e = _runs(b)
        parts.append((orient, inward, rows + 1, s, e))
    return _Edges(
        orient=np.concatenate([np.full(x[2].size, x[0], dtype=np.int64) for x in parts]),
        line=np.concatenate([x[2] for x in parts]),
        start=np.concatenate([x[3] for x in parts]),
        stop=np.concatenate([x[4] for x in parts]),
        inward=np.concatenate([np.full(x[2].size, x[1], dtype=np.int64) for x in parts]),
    )


def _place_doors(
    rng: np.random.Generator, p: BoolArray, fam: FamilyParams, cells: _Cells
) -> tuple[BoolArray, BoolArray, BoolArray] | None:
    """Doors on a padded crop: (door_h (H+1, W), door_v (H, W+1), clearance (H, W)), None to redraw."""
    hh, ww = p.shape
    edges = _wall_edges(p)
    length = edges.stop - edges.start
    g = cells.corner_gap
    door_h = np.zeros((hh + 1, ww), dtype=bool)
    door_v = np.zeros((hh, ww + 1), dtype=bool)
    clear = np.zeros((hh, ww), dtype=bool)
    nw = np.asarray(fam.n_doors_weights, dtype=np.float64)
    n_doors = int(rng.choice(3, p=nw / nw.sum())) + 1
    placed = 0
    for _ in range(4 * n_doors):
        if placed == n_doors:
            break
        width = _ri(rng, cells.door_min, cells.door_max)
        slack = length - 2 * g - width + 1
        ok = np.flatnonzero(slack > 0)
        if ok.size == 0:
            continue
        e = int(ok[rng.choice(ok.size, p=slack[ok] / slack[ok].sum())])
        o = int(edges.start[e]) + g + int(rng.integers(int(slack[e])))
        line, inward = int(edges.line[e]), int(edges.inward[e])
        lo, hi = max(0, o - cells.spacing), o + width + cells.spacing
        if edges.orient[e] == 0:
            if door_h[line, lo:hi].any():
                continue
            door_h[line, o : o + width] = True
            r0, r1 = (line, line + cells.clearance) if inward > 0 else (line - cells.clearance, line)
            clear[max(0, r0) : r1, o : o + width] = True
        else:
            if door_v[lo:hi, line].any():
                continue
            door_v[o : o + width, line] = True
            c0, c1 = (line, line + cells.clearance) if inward > 0 else (line - cells.clearance, line)
            clear[o : o + width, max(0, c0) : c1] = True
        placed += 1
    if placed == 0:
        return None
    return door_h, door_v, clear & p


def _integral(a: BoolArray) -> IntArray:
    s = np.zeros((a.shape[0] + 1, a.shape[1] + 1), dtype=np.int64)
    np.cumsum(np.cumsum(a, axis=0, dtype=np.int64), axis=1, out=s[1:, 1:])
    return s


def _window_sum(s: IntArray, h: int, w: int) -> IntArray:
    """Sum of every h x w window of the array whose integral image is ``s``: (H-h+1, W-w+1)."""
    return np.asarray(s[h:, w:] - s[:-h, w:] - s[h:, :-w] + s[:-h, :-w])


class _Furnisher:
    """Incremental furniture placement on a padded crop ``p`` (interior), keeping free space sound."""

    def __init__(self, p: BoolArray, clear: BoolArray, cells: _Cells) -> None:
        self.p = p
        self.out = ~p
        self.clear = clear
        self.cells = cells
        self.furn = np.zeros_like(p)
        self.k = max(1, cells.passage)
        self.base_slivers = self._slivers(p)
        self._refresh()
        out_i = self.out.astype(np.int64)
        self.row_cum = np.zeros((p.shape[0], p.shape[1] + 1), dtype=np.int64)
        np.cumsum(out_i, axis=1, out=self.row_cum[:, 1:])
        self.col_cum = np.zeros((p.shape[0] + 1, p.shape[1]), dtype=np.int64)
        np.cumsum(out_i, axis=0, out=self.col_cum[1:])

    def _refresh(self) -> None:
        self.s_occ = _integral(self.out | self.furn | self.clear)
        self.s_occ2 = _integral(self.out | self.furn)

    def _slivers(self, free: BoolArray) -> BoolArray:
        """Free cells that no k x k block of free cells covers."""
        k = self.k
        if k <= 1:
            return np.zeros_like(free)
        full = _window_sum(_integral(free), k, k) == k * k  # (H-k+1, W-k+1), top-left corners
        padded = np.zeros((free.shape[0] + k - 1, free.shape[1] + k - 1), dtype=bool)
        padded[k - 1 : k - 1 + full.shape[0], k - 1 : k - 1 + full.shape[1]] = full
        covered = _window_sum(_integral(padded), k, k) > 0
        return free & ~covered

    def _wall_candidates(self, a: int, d: int) -> list[tuple[int, int, int, int, IntArray]]:
        """Top-left corners where an a (along the wall) x d (depth) block backs fully onto a wall."""
        hh, ww = self.p.shape
        out: list[tuple[int, int, int, int, IntArray]] = []
        # Against a horizontal wall: d rows x a columns, the row below or above all outside.
        if d <= hh and a <= ww:
            fit = _window_sum(self.s_occ, d, a) == 0
            ors = self.row_cum[:, a:] - self.row_cum[:, :-a]  # (H, W-a+1) outside cells in a row window
            back = np.zeros_like(fit)
            back[1:] |= ors[: hh - d] == a
            back[:-1] |= ors[d:] == a
            idx = np.flatnonzero(fit & back)
            if idx.size:
                out.append((d, a, fit.shape[0], fit.shape[1], idx))
        # Against a vertical wall: a rows x d columns, the column left or right all outside.
        if a <= hh and d <= ww:
            fit = _window_sum(self.s_occ, a, d) == 0
            ocs = self.col_cum[a:, :] - self.col_cum[:-a, :]  # (H-a+1, W)
            back = np.zeros_like(fit)
            back[:, 1:] |= ocs[:, : ww - d] == a
            back[:, :-1] |= ocs[:, d:] == a
            idx = np.flatnonzero(fit & back)
            if idx.size:
                out.append((a, d, fit.shape[0], fit.shape[1], idx))
        return out

    def _island_candidates(self, h: int, w: int) -> list[tuple[int, int, int, int, IntArray]]:
        g = self.cells.island_gap
        hh, ww = self.p.shape
        if h + 2 * g > hh or w + 2 * g > ww:
            return []
        fit2 = _window_sum(self.s_occ2, h + 2 * g, w + 2 * g) == 0
        fit = _window_sum(self.s_occ, h, w) == 0
        ok = fit2 & fit[g : g + fit2.shape[0], g : g + fit2.shape[1]]
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return []
        # Shift the (expanded) window corners to block corners: +g rows and columns.
        ii, jj = np.divmod(idx, fit2.shape[1])
        return [(h, w, fit.shape[0], fit.shape[1], (ii + g) * fit.shape[1] + (jj + g))]

    def try_place(self, rng: np.random.Generator, a: int, d: int, island: bool) -> int:
        """Place one block; return its cell count (0 when nothing fits or the free space would break)."""
        if island:
            h, w = (d, a) if rng.random() < 0.5 else (a, d)
            cands = self._island_candidates(h, w)
        else:
            cands = self._wall_candidates(a, d)
        total = sum(int(c[4].size) for c in cands)
        if total == 0:
            return 0
        r = int(rng.integers(total))
        for bh, bw, _, fw, idx in cands:
            if r < idx.size:
                h, w = bh, bw
                i, j = divmod(int(idx[r]), fw)
                break
            r -= int(idx.size)
        self.furn[i : i + h, j : j + w] = True
        if not self._free_ok():
            self.furn[i : i + h, j : j + w] = False
            return 0
        self._refresh()
        return h * w

    def _free_ok(self) -> bool:
        free = self.p & ~self.furn
        _, n = ndimage.label(free, structure=FOUR_CONNECTED)
        if n != 1:
            return False
        return not bool(np.any(self._slivers(free) & ~self.base_slivers))


def _furnish_crop(
    rng: np.random.Generator,
    p: BoolArray,
    clear: BoolArray,
    fam: FamilyParams,
    cells: _Cells,
    max_attempts: int,
) -> BoolArray | None:
    """Furniture mask on a padded crop, or None when the fraction range was not reached."""
    n_int = int(p.sum())
    lo, hi = fam.furniture_fraction_range
    min_cells, max_cells = math.ceil(lo * n_int - 1e-9), math.floor(hi * n_int + 1e-9)
    if min_cells > max_cells:
        return None
    target = rng.uniform(lo, hi) * n_int
    f = _Furnisher(p, clear, cells)
    fw = np.asarray(fam.furniture_weights, dtype=np.float64)
    fw = fw / fw.sum()
    c = cells.cell_size_m
    count = 0
    for _ in range(max_attempts):
        if count >= target:
            break
        kind = FURNITURE_CATALOGUE[int(rng.choice(fw.size, p=fw))]
        a = max(1, round(rng.uniform(*kind.length_range_m) / c))
        d = max(1, round(rng.uniform(*kind.depth_range_m) / c))
        if count + a * d > max_cells:
            continue
        island = bool(rng.random() >= kind.wall_prob)
        count += f.try_place(rng, a, d, island)
    if count < min_cells:
        return None
    return f.furn


def _check_interior(interior: NDArray[np.bool_]) -> BoolArray:
    m = np.asarray(interior)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise InvalidInputError(f"interior has shape {m.shape}, expected a square (n, n)")
    m = m.astype(bool)
    if not m.any():
        raise EmptyGeometryError("the interior mask is empty; a room needs at least one interior cell")
    _, n = ndimage.label(m, structure=FOUR_CONNECTED)
    if n != 1:
        raise InvalidInputError(
            f"the interior mask has {n} 4-connected components; furnish one room at a time"
        )
    return m


def _furnish(
    interior: BoolArray,
    rng: np.random.Generator,
    params: RoomGenParams,
    fam: FamilyParams,
    cells: _Cells,
    tries: int,
) -> FloorPlanGrid | None:
    """Doors and furniture for a full-grid interior mask, or None after ``tries`` failed draws."""
    n = interior.shape[0]
    rows = np.flatnonzero(interior.any(axis=1))
    cols = np.flatnonzero(interior.any(axis=0))
    r0, c0 = int(rows[0]), int(cols[0])
    p = _pad1(interior[r0 : rows[-1] + 1, c0 : cols[-1] + 1])
    for _ in range(tries):
        doors = _place_doors(rng, p, fam, cells)
        if doors is None:
            continue
        door_h_c, door_v_c, clear = doors
        furn = _furnish_crop(rng, p, clear, fam, cells, params.max_furniture_attempts)
        if furn is None:
            continue
        hc, wc = p.shape[0] - 2, p.shape[1] - 2
        cell_labels = np.zeros((n, n), dtype=np.uint8)
        core = p[1:-1, 1:-1].astype(np.uint8) * np.uint8(Cell.IN)
        core[furn[1:-1, 1:-1]] = Cell.FURN
        cell_labels[r0 : r0 + hc, c0 : c0 + wc] = core
        door_h = np.zeros((n + 1, n), dtype=bool)
        door_v = np.zeros((n, n + 1), dtype=bool)
        hi, hj = np.nonzero(door_h_c)
        door_h[hi - 1 + r0, hj - 1 + c0] = True
        vi, vj = np.nonzero(door_v_c)
        door_v[vi - 1 + r0, vj - 1 + c0] = True
        return make_grid(cell_labels, door_h, door_v, cell_size_m=cells.cell_size_m)
    return None


def _longest_wall_cells(interior: BoolArray) -> int:
    e = _wall_edges(_pad1(_crop(interior)))
    return int((e.stop - e.start).max())


def furnish_footprint(
    interior: NDArray[np.bool_],
    rng: np.random.Generator,
    params: RoomGenParams = RoomGenParams(),
    family: RoomFamily = "complex",
    cell_size_m: float = 0.25,
) -> FloorPlanGrid:
    """Doors and furniture for a given footprint, with the generator's rules.

    Parameters
    ----------
    interior : (n, n) bool, the footprint's cells (one 4-connected component).
    rng : random generator (all draws come from it).
    params : generator parameters; door widths, clearances and the family's door count and
        furniture knobs are used.
    family : whose door-count and furniture knobs to use.
    cell_size_m : side of a cell, metres.

    Returns
    -------
    FloorPlanGrid with cells IN / FURN inside the footprint, walls on its boundary and doors on them.

    Raises
    ------
    InvalidInputError
        If the mask is not square or not one component, if no wall is long enough for a door
        (door width plus twice the corner gap), or if no furniture layout in the family's range was
        found after ``params.max_retries`` draws.
    EmptyGeometryError
        If the mask is empty.
    """
    m = _check_interior(interior)
    fam = params.family_params(family)
    cells = _Cells.of(params, cell_size_m)
    need = cells.door_min + 2 * cells.corner_gap
    longest = _longest_wall_cells(m)
    if longest < need:
        raise InvalidInputError(
            f"the footprint's longest straight wall is {longest} cells ({longest * cell_size_m:.2f} m); a door "
            f"needs {need} cells ({need * cell_size_m:.2f} m: the door and a corner gap on each side)"
        )
    grid = _furnish(m, rng, params, fam, cells, params.max_retries)
    if grid is None:
        lo, hi = fam.furniture_fraction_range
        raise InvalidInputError(
            f"no furniture layout covering {lo:.0%} to {hi:.0%} of this {int(m.sum())}-cell footprint was found "
            f"in {params.max_retries} tries; widen furniture_fraction_range or pass a larger footprint"
        )
    return grid


def generate_room(
    rng: np.random.Generator,
    family: RoomFamily = "complex",
    grid: GridParams = GridParams(),
    params: RoomGenParams = RoomGenParams(),
    footprints: Sequence[Polygon] | None = None,
    *,
    shape: RoomShape | None = None,
) -> FloorPlanGrid:
    """A random single room with doors and furniture, placed at a random position in the grid.

    Parameters
    ----------
    rng : random generator; the same generator state gives the same room.
    family : "simple" (LIFULL-like), "complex" (Matterport-like) or "real" (a footprint from
        ``footprints``, turned by a random multiple of 90 degrees and mirrored as ``params`` says).
    grid : the grid (cells per side, cell size, margin).
    params : generator parameters.
    footprints : polygons in metres (any position, axis-aligned; see
        :func:`w2m_core.synth.real_footprints.load_ilc_footprints`); required for "real".
    shape : force one of :data:`ROOM_SHAPES` for a synthetic family (the box is enlarged if needed).

    Returns
    -------
    FloorPlanGrid of ``grid.n_cells`` cells per side with ``grid.cell_size_m`` cells.

    Raises
    ------
    InvalidInputError
        For an unknown family or shape, "real" without footprints, a grid too small for rooms with
        the margin, or when no valid room was drawn in ``params.max_retries`` tries (for "real":
        when no footprint fits the grid).
    """
    fam = params.family_params(family)
    if shape is not None and shape not in ROOM_SHAPES:
        raise InvalidInputError(f"shape={shape!r}; use one of {ROOM_SHAPES}")
    n, c = grid.n_cells, grid.cell_size_m
    margin = max(grid.margin_cells, params.margin_cells)
    max_side = n - 2 * margin
    cells = _Cells.of(params, c)
    if max_side < max(cells.min_side, cells.door_min + 2 * cells.corner_gap):
        raise InvalidInputError(f"a {n}-cell grid with a margin of {margin} cells leaves no room for a room")
    if family == "real" and (footprints is None or len(footprints) == 0):
        raise InvalidInputError(
            "family='real' needs footprints (metric polygons); load them with "
            "w2m_core.synth.real_footprints.load_ilc_footprints()"
        )
    for _ in range(params.max_retries):
        if family == "real":
            assert footprints is not None
            m = _draw_real_mask(rng, footprints, params, c, max_side)
        else:
            m = _draw_synthetic_mask(rng, fam, cells, max_side, shape)
        if m is None:
            continue
        if _longest_wall_cells(m) < cells.door_min + 2 * cells.corner_gap:
            continue
        h, w = m.shape
        i0 = _ri(rng, margin, n - margin - h)
        j0 = _ri(rng, margin, n - margin - w)
        interior = np.zeros((n, n), dtype=bool)
        interior[i0 : i0 + h, j0 : j0 + w] = m
        room = _furnish(interior, rng, params, fam, cells, tries=3)
        if room is not None:
            return room
    what = "no footprint fits the grid or takes doors and furniture" if family == "real" else "no valid room"
    raise InvalidInputError(
        f"{what} in {params.max_retries} tries (family={family!r}, shape={shape!r}); check the family's size and "
        "furniture knobs against the grid"
    )


# --------------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class RoomStats:
    """Summary numbers of one room.

    Attributes
    ----------
    area_m2 : floor area of the interior (furniture included), m2.
    width_m, height_m : sides of the interior's axis-aligned bounding box, metres.
    diagonal_m : diagonal of that bounding box, metres.
    n_doors : number of doors (maximal straight runs of door segments).
    furniture_fraction : furniture cells / interior cells (0 for an empty interior).
    n_furniture_regions : 4-connected components of furniture cells.
    """

    area_m2: float
    width_m: float
    height_m: float
    diagonal_m: float
    n_doors: int
    furniture_fraction: float
    n_furniture_regions: int


def room_stats(grid: FloorPlanGrid) -> RoomStats:
    """Area, bounding-box diagonal, door count and furniture fraction of a room grid.

    Examples
    --------
    >>> import numpy as np
    >>> from w2m_core.grid import make_grid
    >>> cells = np.zeros((20, 20), np.uint8); cells[2:14, 2:18] = 1   # 3 m x 4 m
    >>> s = room_stats(make_grid(cells))
    >>> s.area_m2, round(s.diagonal_m, 3), s.n_doors
    (12.0, 5.0, 0)
    """
    c = grid.cell_size_m
    interior = grid.interior
    n_int = int(interior.sum())
    if n_int == 0:
        return RoomStats(0.0, 0.0, 0.0, 0.0, 0, 0.0, 0)
    rows = np.flatnonzero(interior.any(axis=1))
    cols = np.flatnonzero(interior.any(axis=0))
    h_m = float(rows[-1] - rows[0] + 1) * c
    w_m = float(cols[-1] - cols[0] + 1) * c
    n_doors = int(_runs(grid.door_h)[0].size + _runs(grid.door_v.T)[0].size)
    furn = grid.furniture
    _, n_regions = ndimage.label(furn, structure=FOUR_CONNECTED)
    return RoomStats(
        area_m2=n_int * c * c,
        width_m=w_m,
        height_m=h_m,
        diagonal_m=math.hypot(w_m, h_m),
        n_doors=n_doors,
        furniture_fraction=float(furn.sum()) / n_int,
        n_furniture_regions=int(n_regions),
    )
