"""PNG pictures of floor plans, with matplotlib's Agg canvas (no screen, no pyplot state).

:func:`render_room_png` draws a :class:`~w2m_core.types.Plan` with its walks: the input that fed the
networks (the fused walks' inverse-distance map, paper Sec. 6), the plan, its interior, door and
furniture confidences, the walks that were not fused (apart, each in its own frame), a scale bar in
every panel and, for a georeferenced plan, a north arrow; the header reads ``walks 2 / 3 fused``.
:func:`render_plan_png` draws bare grids and arrays the same way. The panels are laid out by
:func:`w2m_core.render.plan_figure`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from w2m_core.geo import Georeference
from w2m_core.render._figure import plan_figure
from w2m_core.render._grid_ax import check_walk_xy
from w2m_core.render._scene import PlanScene, scene_from_plan
from w2m_core.render._style import DPI
from w2m_core.types import CellConfidence, FloorPlanGrid, Plan, Walk

__all__ = ["render_plan_png", "render_room_png", "render_scene_png"]

PathLike = str | os.PathLike[str]


def render_scene_png(path: PathLike, scene: PlanScene) -> Path:
    """Draw ``scene`` (:func:`~w2m_core.render.plan_figure`) to the PNG ``path``; returns the path."""
    p = Path(path)
    plan_figure(scene).savefig(p, dpi=DPI, format="png")
    return p


def render_room_png(
    path: PathLike,
    plan: Plan,
    walks_grid: Sequence[Walk | NDArray[np.float64] | None] | None = None,
    *,
    truth_grid: FloorPlanGrid | None = None,
    georef: Georeference | None = None,
    title: str = "",
    scores_text: str | None = None,
) -> Path:
    """Draw a plan with its walks to a PNG (see :func:`w2m_core.render.scene_from_plan`).

    Parameters
    ----------
    path : the PNG file to write; its folder must exist.
    plan : the plan; ``plan.registration`` says which walks were fused.
    walks_grid : one entry per walk of the plan, in input order, in the plan's grid frame (metres),
        ``None`` for a walk not at hand; default ``plan.walks_grid``.
    truth_grid : the ground truth on the plan's grid, optional.
    georef : where the plan's frame lies on the earth (a georeferenced room), for the north arrow.
    title : figure title.
    scores_text : a line or a few (e.g. precision / recall / F1), printed under the title.

    Returns
    -------
    The path written.

    Raises
    ------
    InvalidInputError
        ``walks_grid`` is not one entry per walk, a walk is not (k, 2) finite metres, or the truth's
        grid is not the plan's.
    """
    scene = scene_from_plan(
        plan, walks_grid, truth_grid=truth_grid, georef=georef, title=title, scores_text=scores_text
    )
    return render_scene_png(path, scene)


def render_plan_png(
    path: PathLike,
    *,
    idm: NDArray[Any],
    plan_grid: FloorPlanGrid,
    truth_grid: FloorPlanGrid | None = None,
    walk_xy_grid_m: NDArray[np.float64] | None = None,
    title: str = "",
    scores_text: str | None = None,
    confidence: CellConfidence | None = None,
    north_rad: float | None = None,
) -> Path:
    """Render the input, the plan and optionally the truth and the confidences of a grid to a PNG.

    Panels: (1) the inverse-distance map with the walk over it; (2) the plan: free interior light
    blue, furniture orange, walls thick black, doors thick green, the walk thin red; (3) the ground
    truth drawn the same way, when given; (4-6) the interior probability, the door probability per
    segment and the furniture probability per cell, when ``confidence`` is given. Every panel shows
    the same square crop, in grid-frame metres with y up, with a scale bar. For a
    :class:`~w2m_core.types.Plan` and its walks use :func:`render_room_png`.

    Parameters
    ----------
    path : the PNG file to write; its folder must exist.
    idm : (n, n) inverse-distance map in [0, 1] on the plan's grid.
    plan_grid : the predicted plan, n x n cells.
    truth_grid : the ground truth on the same grid, optional.
    walk_xy_grid_m : (k, 2) one walk in the grid frame, metres, optional.
    title : figure title.
    scores_text : a line or a few (e.g. precision / recall / F1), printed under the title.
    confidence : per-cell probabilities on the plan's grid, optional.
    north_rad : direction of true north in the grid frame, radians counter-clockwise from +x
        (:func:`w2m_core.render.north_in_grid_rad`); given, the plan panel has a north arrow.

    Returns
    -------
    The path written.

    Raises
    ------
    InvalidInputError
        Shapes do not match the plan's grid (idm not (n, n), truth of another size, walk not (k, 2)).
    """
    walk = check_walk_xy(walk_xy_grid_m, "walk_xy_grid_m")
    scene = PlanScene(
        idm=np.asarray(idm, dtype=np.float64),
        plan_grid=plan_grid,
        truth_grid=truth_grid,
        walks=() if walk is None else (walk,),
        fused=() if walk is None else (True,),
        confidence=confidence,
        north_rad=north_rad,
        title=title,
        scores_text=scores_text,
    )
    return render_scene_png(path, scene)
