"""Pictures of floor plans: PNG panels of the input, the plan and the ground truth."""

from __future__ import annotations

from w2m_core.render._png import PLAN_COLOURS, render_grid_ax, render_plan_png

__all__ = ["PLAN_COLOURS", "render_grid_ax", "render_plan_png"]
