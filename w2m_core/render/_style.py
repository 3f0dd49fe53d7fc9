"""The drawing's colours, colour maps, line widths, sizes and the ids of the artists tests look for."""

from __future__ import annotations

__all__ = [
    "CMAPS",
    "CROP_MARGIN_M",
    "DOOR_LW",
    "DPI",
    "GID_NORTH_ARROW",
    "GID_SCALE_BAR",
    "GID_WALK_COUNT",
    "PANEL_IN",
    "PLAN_COLOURS",
    "WALK_LW",
    "WALL_LW",
    "walk_gid",
]

PLAN_COLOURS: dict[str, str] = {
    "out": "#eeeeee",
    "in": "#cfe2f3",
    "furniture": "#f08c2e",
    "wall": "#1b1b1b",
    "door": "#1a9641",
    "walk": "#d7191c",
    "walk_on_idm": "#ff33dd",
    "walk_not_fused": "#7b3294",
}
"""Colours of the drawing, by element (matplotlib colour strings)."""

CMAPS: dict[str, str] = {
    "idm": "viridis",
    "interior": "Blues",
    "door": "Greens",
    "furniture": "Oranges",
}
"""Colour maps of the value panels, all on [0, 1]."""

WALL_LW = 3.2
DOOR_LW = 6.0
WALK_LW = 0.9
CROP_MARGIN_M = 1.0
PANEL_IN = 4.3
DPI = 100

GID_NORTH_ARROW = "north-arrow"
GID_SCALE_BAR = "scale-bar"
GID_WALK_COUNT = "walk-count"


def walk_gid(k: int, fused: bool) -> str:
    """The id of walk ``k``'s polyline: ``walk-fused-<k>`` or ``walk-not-fused-<k>`` (0-based ``k``).

    >>> walk_gid(2, False)
    'walk-not-fused-2'
    """
    return f"walk-{'fused' if fused else 'not-fused'}-{k}"
