"""Synthetic walks, canonical rooms and invariance asserts, public, for our tests and yours.

The named canonical cases (as shapely's ``tests/common.py``): a straight 20 m walk, a rectangle
loop, a walk with a NaN, unsorted time, an L-shaped, a U-shaped and a furnished room; and
:func:`assert_plan_follows_motion`: rotating and shifting the walk rotates and shifts the plan.
"""

from w2m_core.testing._invariance import assert_plan_follows_motion
from w2m_core.testing._rooms import C, N, furnished_room, l_room, rect_cells, u_room
from w2m_core.testing._walks import moved_walk, rectangle_loop, straight_walk, unsorted_time, walk_with_nan

__all__ = [
    "C",
    "N",
    "assert_plan_follows_motion",
    "furnished_room",
    "l_room",
    "moved_walk",
    "rect_cells",
    "rectangle_loop",
    "straight_walk",
    "u_room",
    "unsorted_time",
    "walk_with_nan",
]
