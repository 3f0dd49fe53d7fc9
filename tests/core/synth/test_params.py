"""The range checks of the synthetic-data parameters (``w2m_core.params.check_range``)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.params import check_range
from w2m_core.synth.imu import ImuSimParams
from w2m_core.synth.rooms import FurnitureKind, RoomGenParams
from w2m_core.synth.walks import OdometryErrorParams, WalkSimParams


@pytest.mark.parametrize(
    ("r", "kw"),
    [
        ((0.0, 0.0), {}),
        ((-5.0, 5.0), {}),
        ((0.0, 1.0), {"lo": 0.0, "hi": 1.0}),
        ((0.1, 1.0), {"lo": 0.0, "strict_lo": True}),
        ((1, 3), {"lo": 0.0}),
        ((0.0, math.inf), {"lo": 0.0, "allow_inf": True}),
    ],
)
def test_check_range_accepts(r: tuple[float, float], kw: dict[str, float | bool]) -> None:
    check_range("x", r, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("r", "kw", "message"),
    [
        ((2.0, 1.0), {}, "low <= high"),
        ((math.nan, 1.0), {}, "finite"),
        ((math.nan, 1.0), {"allow_inf": True}, "low <= high"),
        ((0.0, math.inf), {}, "finite"),
        ((-1.0, 1.0), {"lo": 0.0}, r"use 0.0 <= low <= high"),
        ((0.0, 1.0), {"lo": 0.0, "strict_lo": True}, r"use 0.0 < low <= high"),
        ((0.0, 2.0), {"lo": 0.0, "hi": 1.0}, r"use 0.0 <= low <= high <= 1.0"),
        ((0.0, 2.0), {"hi": 1.0}, r"use low <= high <= 1.0"),
        ((1.0, 2.0, 3.0), {}, "pair"),
    ],
)
def test_check_range_rejects_and_names_the_parameter(
    r: tuple[float, ...], kw: dict[str, float | bool], message: str
) -> None:
    with pytest.raises(InvalidInputError, match=message) as info:
        check_range("speed_range_mps", r, **kw)  # type: ignore[arg-type]
    assert str(info.value).startswith(f"speed_range_mps={r}")


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: WalkSimParams(speed_range_mps=(0.0, 1.0)), "speed_range_mps"),
        (lambda: WalkSimParams(wander_coverage_range=(0.3, 1.2)), "wander_coverage_range"),
        (lambda: WalkSimParams(visits_n_poi_range=(3, 1)), "visits_n_poi_range"),
        (lambda: OdometryErrorParams(scale_error_range=(-1.0, 0.0)), "scale_error_range"),
        (lambda: OdometryErrorParams(still_start_range_s=(-1.0, 0.0)), "still_start_range_s"),
        (lambda: ImuSimParams(pitch_range_rad=(0.1, 1.6)), "pitch_range_rad"),
        (
            lambda: ImuSimParams(walk_frame_rotation_range_rad=(0.0, math.inf)),
            "walk_frame_rotation_range_rad",
        ),
        (lambda: RoomGenParams(door_width_range_m=(0.0, 1.0)), "door_width_range_m"),
        (lambda: FurnitureKind("bed", (0.0, 1.0), (1.9, 2.1), 0.9), "bed: length_range_m"),
    ],
)
def test_parameter_classes_check_their_ranges(make: Callable[[], object], name: str) -> None:
    with pytest.raises(InvalidInputError, match=name):
        make()


def test_room_families_accept_an_open_area_range() -> None:
    fam = RoomGenParams().complex
    assert replace(fam, area_range_m2=(4.0, math.inf)).area_range_m2[1] == math.inf
    with pytest.raises(InvalidInputError, match="furniture_fraction_range"):
        replace(fam, furniture_fraction_range=(0.1, 0.95))
