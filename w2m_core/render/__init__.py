"""Pictures of floor plans: PNG panels of the input, the plan, its confidences and the ground truth.

:func:`render_room_png` draws a plan with its walks (fused or not); :func:`render_plan_png` draws bare
grids; :class:`PlanScene` is what a picture shows and :func:`plan_figure` its matplotlib figure, for
inspection.
"""

from __future__ import annotations

from w2m_core.render._figure import panel_titles, plan_figure, walk_count_text
from w2m_core.render._grid_ax import render_grid_ax
from w2m_core.render._png import render_plan_png, render_room_png, render_scene_png
from w2m_core.render._scene import PlanScene, fused_idm, north_in_grid_rad, scene_from_plan
from w2m_core.render._style import PLAN_COLOURS, walk_gid

__all__ = [
    "PLAN_COLOURS",
    "PlanScene",
    "fused_idm",
    "north_in_grid_rad",
    "panel_titles",
    "plan_figure",
    "render_grid_ax",
    "render_plan_png",
    "render_room_png",
    "render_scene_png",
    "scene_from_plan",
    "walk_count_text",
    "walk_gid",
]
