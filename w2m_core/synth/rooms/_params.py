"""Parameters of the room generator: furniture kinds, room families, door and clearance sizes.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 3.2 and Table 1 (the LIFULL HOME'S and Matterport3D
rooms the families mimic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.params import NON_NEGATIVE, POSITIVE, UNIT, Interval, check_fields, check_range

RoomFamily = Literal["simple", "complex", "real"]
RoomShape = Literal["rect", "L", "T", "U", "Z", "notch", "closet"]
ROOM_FAMILIES: tuple[RoomFamily, ...] = get_args(RoomFamily)
ROOM_SHAPES: tuple[RoomShape, ...] = get_args(RoomShape)

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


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
        check_range(f"{self.name}: length_range_m", self.length_range_m, lo=0.0, strict_lo=True)
        check_range(f"{self.name}: depth_range_m", self.depth_range_m, lo=0.0, strict_lo=True)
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
        check_fields(
            self,
            {
                "bbox_area_median_m2": POSITIVE,
                "bbox_area_sigma_log": NON_NEGATIVE,
                "aspect_max": Interval(1.0),
                "min_bbox_side_m": POSITIVE,
                "extra_feature_prob": UNIT,
            },
        )
        check_range("bbox_area_range_m2", self.bbox_area_range_m2, lo=1e-9, allow_inf=True)
        check_range("area_range_m2", self.area_range_m2, lo=0.0, allow_inf=True)
        _check_weights("shape_weights", self.shape_weights, len(ROOM_SHAPES))
        _check_weights("n_doors_weights", self.n_doors_weights, 3)
        check_range("furniture_fraction_range", self.furniture_fraction_range, lo=0.0, hi=0.9)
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
        check_range("door_width_range_m", self.door_width_range_m, lo=1e-9)
        gaps = ("door_corner_gap_m", "door_spacing_m", "door_clearance_depth_m", "island_gap_m")
        rules = {**dict.fromkeys(gaps, NON_NEGATIVE), "min_side_m": POSITIVE, "min_passage_m": NON_NEGATIVE}
        check_fields(self, rules)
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
class Cells:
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
    def of(params: RoomGenParams, cell_size_m: float) -> Cells:
        """The lengths of ``params`` in cells of ``cell_size_m`` metres."""

        def cells(x_m: float) -> int:
            return round(x_m / cell_size_m + 1e-9)

        door_min = max(1, math.ceil(params.door_width_range_m[0] / cell_size_m - 1e-9))
        door_max = max(door_min, math.floor(params.door_width_range_m[1] / cell_size_m + 1e-9))
        return Cells(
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
