"""The figure of a :class:`~w2m_core.render.PlanScene`: its panels laid out, titled and marked.

Panels, in order (up to five in one row, else four a row): the network input (the fused walks' inverse-distance map with
those walks over it); the plan; the ground truth when known; the interior probability, when per-cell
probabilities are known; the door confidence and the furniture confidence, when per-cell
probabilities or the plan's features are known; the walks that were not fused, each in its own
frame, when there are any. The grid panels share one square crop (the interiors and the fused walks,
plus 1 m) in grid-frame metres with y up, and each has a scale bar; the plan panel has a north arrow
when the plan is georeferenced. The header says how many walks were fused (``walks 2 / 3 fused``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from w2m_core.render._confidence import (
    draw_door_confidence,
    draw_furniture_confidence,
    draw_interior_probability,
)
from w2m_core.render._grid_ax import draw_walk, render_grid_ax
from w2m_core.render._marks import add_north_arrow, add_scale_bar
from w2m_core.render._not_fused import draw_walks_not_fused
from w2m_core.render._scene import PlanScene
from w2m_core.render._style import (
    CMAPS,
    CROP_MARGIN_M,
    DOOR_LW,
    DPI,
    GID_WALK_COUNT,
    PANEL_IN,
    PLAN_COLOURS,
    WALL_LW,
    walk_gid,
)

__all__ = ["panel_titles", "plan_figure", "walk_count_text"]

_MAX_COLS = 4


def walk_count_text(scene: PlanScene) -> str:
    """``"walks 2 / 3 fused"`` (and how many are not at hand to draw); empty without walks."""
    w = len(scene.walks)
    if not w:
        return ""
    text = f"walks {scene.n_fused} / {w} fused"
    missing = sum(xy is None for xy in scene.walks)
    return text + (f"; {missing} not at hand, not drawn" if missing else "")


def panel_titles(scene: PlanScene) -> list[str]:
    """The panels of ``scene``'s figure, by title, in order."""
    n_drawn = len(scene.walks_drawn(fused=True))
    titles = ["input: inverse-distance map" + (f" of {n_drawn} fused walks" if n_drawn > 1 else ""), "plan"]
    if scene.truth_grid is not None:
        titles.append("ground truth")
    if scene.confidence is not None:
        titles.append("interior probability")
    if scene.confidence is not None or scene.doors is not None:
        titles.append("door confidence")
    if scene.confidence is not None or scene.furniture is not None:
        titles.append("furniture confidence")
    if not all(scene.fused):
        titles.append("walks not fused (own frames, not placed)")
    return titles


def _crop_m(scene: PlanScene) -> tuple[float, float, float, float]:
    """Square (x0, x1, y0, y1) around the interiors and the fused walks, plus the margin."""
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for g in (scene.plan_grid, scene.truth_grid):
        if g is None:
            continue
        rows = np.flatnonzero(g.interior.any(axis=1))
        cols = np.flatnonzero(g.interior.any(axis=0))
        if rows.size:
            c = g.cell_size_m
            lo = np.minimum(lo, [cols[0] * c, rows[0] * c])
            hi = np.maximum(hi, [(cols[-1] + 1) * c, (rows[-1] + 1) * c])
    for _, xy in scene.walks_drawn(fused=True):
        lo = np.minimum(lo, xy.min(axis=0))
        hi = np.maximum(hi, xy.max(axis=0))
    if not np.all(np.isfinite(lo)):
        size_m = scene.plan_grid.n_cells * scene.plan_grid.cell_size_m
        return 0.0, size_m, 0.0, size_m
    lo, hi = lo - CROP_MARGIN_M, hi + CROP_MARGIN_M
    centre, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    return (
        float(centre[0] - half),
        float(centre[0] + half),
        float(centre[1] - half),
        float(centre[1] + half),
    )


def _draw_walks(ax: Axes, scene: PlanScene, colour: str) -> None:
    for k, xy in scene.walks_drawn(fused=True):
        draw_walk(ax, xy, colour, gid=walk_gid(k, fused=True))


def _draw_panel(ax: Axes, title: str, scene: PlanScene) -> ScalarMappable | None:
    """Draw one panel; returns the mapping of its colour bar, if it has one."""
    bar: ScalarMappable | None = None
    if title.startswith("input"):
        size_m = scene.plan_grid.n_cells * scene.plan_grid.cell_size_m
        bar = ax.imshow(
            scene.idm,
            origin="lower",
            extent=(0.0, size_m, 0.0, size_m),
            cmap=CMAPS["idm"],
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
        )
        _draw_walks(ax, scene, PLAN_COLOURS["walk_on_idm"])
    elif title == "plan":
        render_grid_ax(ax, scene.plan_grid)
        _draw_walks(ax, scene, PLAN_COLOURS["walk"])
    elif title == "ground truth":
        assert scene.truth_grid is not None
        render_grid_ax(ax, scene.truth_grid)
        _draw_walks(ax, scene, PLAN_COLOURS["walk"])
    elif title == "interior probability":
        bar = draw_interior_probability(ax, scene)
    elif title == "door confidence":
        bar = draw_door_confidence(ax, scene)
    elif title == "furniture confidence":
        bar = draw_furniture_confidence(ax, scene)
    else:
        draw_walks_not_fused(ax, scene)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=10)
    return bar


def _legend_handles(scene: PlanScene) -> list[Any]:
    handles: list[Any] = [
        Patch(facecolor=PLAN_COLOURS["in"], edgecolor="#999999", label="interior"),
        Line2D([], [], color=PLAN_COLOURS["wall"], lw=WALL_LW, label="wall"),
        Line2D([], [], color=PLAN_COLOURS["door"], lw=DOOR_LW, label="door"),
    ]
    grids = [g for g in (scene.plan_grid, scene.truth_grid) if g is not None]
    if any(g.furniture.any() for g in grids):
        handles.insert(1, Patch(facecolor=PLAN_COLOURS["furniture"], label="furniture"))
    if scene.walks_drawn(fused=True):
        label = "walk (start •)" if len(scene.walks) == 1 else "fused walks (start •)"
        handles.append(Line2D([], [], color=PLAN_COLOURS["walk"], lw=1.5, marker="o", ms=4, label=label))
    if scene.walks_drawn(fused=False):
        handles.append(
            Line2D(
                [],
                [],
                color=PLAN_COLOURS["walk_not_fused"],
                lw=1.5,
                ls=(0, (4, 2)),
                marker="o",
                ms=4,
                label="walks not fused (own panel)",
            )
        )
    return handles


def plan_figure(scene: PlanScene) -> Figure:
    """The figure of ``scene`` (an Agg canvas, no pyplot state), ready to inspect or save.

    Artists carry ids for inspection: each walk's polyline ``walk-fused-<k>`` / ``walk-not-fused-<k>``
    (start dot: ``...-start``), ``scale-bar``, ``north-arrow``, ``walk-count``.
    """
    titles = panel_titles(scene)
    n = len(titles)
    ncols = n if n <= _MAX_COLS + 1 else _MAX_COLS  # five still fit a row; more wrap four a row
    nrows = math.ceil(n / ncols)
    header = [
        (t, gid)
        for t, gid in ((walk_count_text(scene), GID_WALK_COUNT), (scene.scores_text or "", "scores"))
        if t
    ]
    n_text = sum(t.count("\n") + 1 for t, _ in header)
    top_in = (0.45 if scene.title else 0.15) + 0.2 * n_text
    bottom_in, right_in, row_gap_in = 0.7, 0.8, 0.75
    fig_w = PANEL_IN * ncols + 0.2 + right_in
    fig_h = PANEL_IN * nrows + row_gap_in * (nrows - 1) + top_in + bottom_in
    fig = Figure(figsize=(fig_w, fig_h), dpi=DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(
        left=0.55 / fig_w,
        right=1 - right_in / fig_w,
        bottom=bottom_in / fig_h,
        top=1 - top_in / fig_h,
        wspace=0.3,
        hspace=row_gap_in / PANEL_IN,
    )
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.remove()
    x0, x1, y0, y1 = _crop_m(scene)
    for i, (ax, title) in enumerate(zip(axes, titles, strict=False)):
        bar = _draw_panel(ax, title, scene)
        if bar is not None:
            fig.colorbar(bar, cax=ax.inset_axes((1.02, 0.0, 0.035, 1.0)))
        if not title.startswith("walks not fused"):
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            add_scale_bar(ax, x1 - x0)
        if title == "plan" and scene.north_rad is not None:
            add_north_arrow(ax, scene.north_rad)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))
        ax.set_xlabel("x [m]", fontsize=9)
        if i % ncols == 0:
            ax.set_ylabel("y [m]", fontsize=9)
        ax.tick_params(labelsize=8)

    handles = _legend_handles(scene)
    fig.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=len(handles),
        frameon=False,
        fontsize=9,
    )
    if scene.title:
        fig.suptitle(scene.title, y=1 - 0.1 / fig_h, va="top", fontsize=12)
    y = 1 - (top_in - 0.05) / fig_h
    for text, gid in reversed(header):  # bottom line first
        fig.text(0.5, y, text, ha="center", va="bottom", fontsize=9, family="monospace", gid=gid)
        y += 0.2 * (text.count("\n") + 1) / fig_h
    return fig
