"""Invariance asserts: a plan follows its walk through a rigid motion, and ignores a shift of time."""

from __future__ import annotations

from collections.abc import Callable

from shapely import affinity
from shapely.geometry.base import BaseGeometry

from w2m_core.testing._walks import moved_walk
from w2m_core.types import Plan, Walk


def assert_plan_follows_motion(
    plan_of: Callable[[Walk], Plan],
    walk: Walk,
    rotation_deg: float,
    shift_m: tuple[float, float],
    dt_s: float = 0.0,
    tol_m2: float = 1e-4,
    doors: bool = True,
) -> None:
    """Assert that planning a moved walk gives the moved plan.

    The walk is turned by ``rotation_deg`` about the origin and shifted by ``shift_m`` (and its time
    by ``dt_s``); the plan of the moved walk must be the plan of ``walk`` moved the same way: the
    footprint and the furniture within ``tol_m2`` of symmetric difference and, with ``doors``, the
    same number of doors, each within 1 mm of a moved door.

    Raises
    ------
    AssertionError
        Naming the element that did not follow.
    """
    p0 = plan_of(walk)
    p1 = plan_of(moved_walk(walk, rotation_deg, shift_m, dt_s))

    def move(g: BaseGeometry) -> BaseGeometry:
        out: BaseGeometry = affinity.translate(affinity.rotate(g, rotation_deg, origin=(0, 0)), *shift_m)
        return out

    diff = p1.footprint.symmetric_difference(move(p0.footprint)).area
    assert diff < tol_m2, f"the footprint did not follow the walk ({diff:.2e} m² differ)"
    diff = p1.furniture.symmetric_difference(move(p0.furniture)).area
    assert diff < tol_m2, f"the furniture did not follow the walk ({diff:.2e} m² differ)"
    if not doors:
        return
    assert len(p1.doors) == len(p0.doors), f"{len(p0.doors)} doors became {len(p1.doors)}"
    for d in p0.doors:
        moved = move(d)
        gap = min(moved.hausdorff_distance(e) for e in p1.doors)
        assert gap < 1e-3, f"a door did not follow the walk ({gap:.4f} m off)"
