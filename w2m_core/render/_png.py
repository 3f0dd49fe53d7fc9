"""PNG pictures of floor-plan grids, with matplotlib's Agg canvas (no screen, no pyplot state).

:func:`render_plan_png` draws side-by-side panels: the network input (the inverse-distance map of the
walk, paper Sec. 6), the predicted plan, the ground truth when known and the interior probability when
given. :func:`render_grid_ax` draws one labelled grid on a matplotlib ``Axes`` for reuse elsewhere.

Drawing conventions: free interior cells light blue, furniture cells orange, outside cells light grey;
walls as thick near-black lines and doors as thick green lines, drawn segment by segment from
``seg_h`` / ``seg_v``; the walk as a thin red polyline with a dot at its start. All panels share one
square crop: the union bounding box of the interior cells and the walk, plus 1 m.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types import CellConfidence, FloorPlanGrid, Seg, Walk

__all__ = ["PLAN_COLOURS", "render_grid_ax", "render_plan_png"]

PLAN_COLOURS: dict[str, str] = {
    "out": "#eeeeee",
    "in": "#cfe2f3",
    "furniture": "#f08c2e",
    "wall": "#1b1b1b",
    "door": "#1a9641",
    "walk": "#d7191c",
    "walk_on_idm": "#ff33dd",
}
"""Colours of the drawing, by element (matplotlib colour strings)."""

_WALL_LW = 3.2
_DOOR_LW = 6.0
_WALK_LW = 0.9
_CROP_MARGIN_M = 1.0
_PANEL_IN = 4.3
_DPI = 100

PathLike = str | os.PathLike[str]


def _cell_image(cells: NDArray[np.uint8]) -> NDArray[np.float64]:
    lut = np.array([to_rgba(PLAN_COLOURS[k]) for k in ("out", "in", "furniture")], dtype=np.float64)
    out: NDArray[np.float64] = lut[np.asarray(cells, dtype=np.intp)]
    return out


def _runs(mask: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Maximal runs of True along axis 1: (row, first column, one past the last column)."""
    d = np.diff(np.pad(np.asarray(mask, dtype=np.int8), ((0, 0), (1, 1))), axis=1)
    r0, c0 = np.nonzero(d == 1)
    _, c1 = np.nonzero(d == -1)
    return r0, c0, c1


def _segments_m(
    mask_h: NDArray[np.bool_], mask_v: NDArray[np.bool_], cell_size_m: float
) -> NDArray[np.float64]:
    """(m, 2, 2) endpoints, grid-frame metres, of the straight runs of set segments.

    Collinear neighbouring unit segments are merged, so that thick lines have clean joints.
    """
    c = cell_size_m
    ih, j0, j1 = _runs(mask_h)  # seg_h[i, j] lies on y = i c, x in [j c, (j+1) c]
    jv, i0, i1 = _runs(np.asarray(mask_v).T)  # seg_v[i, j] lies on x = j c, y in [i c, (i+1) c]
    h = np.stack([np.stack([j0 * c, ih * c], -1), np.stack([j1 * c, ih * c], -1)], axis=1)
    v = np.stack([np.stack([jv * c, i0 * c], -1), np.stack([jv * c, i1 * c], -1)], axis=1)
    return np.concatenate([h, v]).astype(np.float64).reshape(-1, 2, 2)


def _walk_xy(walk: NDArray[np.float64] | Walk | None, name: str = "walk") -> NDArray[np.float64] | None:
    if walk is None:
        return None
    xy = np.asarray(walk.xy_m if isinstance(walk, Walk) else walk, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
        raise InvalidInputError(f"{name} has shape {xy.shape}, expected (k, 2) grid-frame metres")
    if not np.all(np.isfinite(xy)):
        raise InvalidInputError(f"{name} contains NaN or inf")
    return xy


def _draw_walk(ax: Axes, xy: NDArray[np.float64], colour: str) -> None:
    ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=_WALK_LW, alpha=0.9, zorder=5, solid_joinstyle="round")
    ax.plot(xy[:1, 0], xy[:1, 1], "o", color=colour, ms=4, zorder=6)


def render_grid_ax(
    ax: Axes,
    grid: FloorPlanGrid,
    walk: NDArray[np.float64] | Walk | None = None,
    *,
    draw_cells: bool = True,
    wall_lw: float = _WALL_LW,
    door_lw: float = _DOOR_LW,
) -> None:
    """Draw a labelled grid (cells, walls, doors) and optionally a walk on ``ax``.

    Parameters
    ----------
    ax : the matplotlib axes; its aspect is set to equal, data units are grid-frame metres with the
        origin lower-left (y up). Limits are left to the caller.
    grid : the grid to draw.
    walk : (k, 2) grid-frame metres (or a :class:`~w2m_core.types.Walk` already in the grid frame),
        drawn as a thin polyline on top.
    draw_cells : paint the cell labels; off, only walls, doors and the walk are drawn (an overlay).
    wall_lw, door_lw : line widths of walls and doors, points.
    """
    size_m = grid.n_cells * grid.cell_size_m
    if draw_cells:
        ax.imshow(
            _cell_image(grid.cells),
            origin="lower",
            extent=(0.0, size_m, 0.0, size_m),
            interpolation="nearest",
            zorder=1,
        )
    walls = _segments_m(grid.seg_h == Seg.WALL, grid.seg_v == Seg.WALL, grid.cell_size_m)
    doors = _segments_m(grid.seg_h == Seg.DOOR, grid.seg_v == Seg.DOOR, grid.cell_size_m)
    if len(walls):
        ax.add_collection(
            LineCollection(
                list(walls), colors=PLAN_COLOURS["wall"], linewidths=wall_lw, capstyle="projecting", zorder=3
            ),
            autolim=False,
        )
    if len(doors):
        ax.add_collection(
            LineCollection(
                list(doors), colors=PLAN_COLOURS["door"], linewidths=door_lw, capstyle="butt", zorder=4
            ),
            autolim=False,
        )
    xy = _walk_xy(walk)
    if xy is not None:
        _draw_walk(ax, xy, PLAN_COLOURS["walk"])
    ax.set_aspect("equal")


def _crop_m(
    grids: list[FloorPlanGrid], walk: NDArray[np.float64] | None, size_m: float
) -> tuple[float, float, float, float]:
    """Square (x0, x1, y0, y1) around the interiors and the walk, plus the margin."""
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for g in grids:
        rows = np.flatnonzero(g.interior.any(axis=1))
        cols = np.flatnonzero(g.interior.any(axis=0))
        if rows.size:
            c = g.cell_size_m
            lo = np.minimum(lo, [cols[0] * c, rows[0] * c])
            hi = np.maximum(hi, [(cols[-1] + 1) * c, (rows[-1] + 1) * c])
    if walk is not None:
        lo = np.minimum(lo, walk.min(axis=0))
        hi = np.maximum(hi, walk.max(axis=0))
    if not np.all(np.isfinite(lo)):
        return 0.0, size_m, 0.0, size_m
    lo, hi = lo - _CROP_MARGIN_M, hi + _CROP_MARGIN_M
    centre, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    return (
        float(centre[0] - half),
        float(centre[0] + half),
        float(centre[1] - half),
        float(centre[1] + half),
    )


def _check_inputs(
    idm: NDArray[Any],
    plan_grid: FloorPlanGrid,
    truth_grid: FloorPlanGrid | None,
    confidence: CellConfidence | None,
) -> NDArray[np.float64]:
    n = plan_grid.n_cells
    a = np.asarray(idm, dtype=np.float64)
    if a.shape != (n, n):
        raise InvalidInputError(f"idm has shape {a.shape}, expected ({n}, {n}) like plan_grid")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("idm contains NaN or inf")
    if truth_grid is not None and (
        truth_grid.n_cells != n or not np.isclose(truth_grid.cell_size_m, plan_grid.cell_size_m)
    ):
        raise InvalidInputError(
            f"truth_grid is {truth_grid.n_cells} x {truth_grid.n_cells} cells of {truth_grid.cell_size_m} m, "
            f"plan_grid {n} x {n} of {plan_grid.cell_size_m} m; they must match"
        )
    if confidence is not None and confidence.interior_prob.shape != (n, n):
        raise InvalidInputError(
            f"confidence.interior_prob has shape {confidence.interior_prob.shape}, expected ({n}, {n})"
        )
    return a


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
) -> Path:
    """Render the input, the plan and optionally the truth and the interior probability to a PNG.

    Panels, left to right: (1) the inverse-distance map with the walk over it; (2) the plan: free
    interior light blue, furniture orange, walls thick black, doors thick green, the walk thin red;
    (3) the ground truth drawn the same way, when given; (4) the interior probability with the plan's
    walls and doors over it, when ``confidence`` is given. Every panel shows the same square crop, in
    grid-frame metres with y up.

    Parameters
    ----------
    path : the PNG file to write; its folder must exist.
    idm : (n, n) inverse-distance map in [0, 1] on the plan's grid.
    plan_grid : the predicted plan, n x n cells.
    truth_grid : the ground truth on the same grid, optional.
    walk_xy_grid_m : (k, 2) the walk in the grid frame, metres, optional.
    title : figure title.
    scores_text : a line or a few (e.g. precision / recall / F1), printed under the title.
    confidence : per-cell probabilities on the plan's grid, optional.

    Returns
    -------
    The path written.

    Raises
    ------
    InvalidInputError
        Shapes do not match the plan's grid (idm not (n, n), truth of another size, walk not (k, 2)).
    """
    a = _check_inputs(idm, plan_grid, truth_grid, confidence)
    walk = _walk_xy(walk_xy_grid_m, "walk_xy_grid_m")
    grids = [plan_grid] + ([truth_grid] if truth_grid is not None else [])
    n_panels = 2 + (truth_grid is not None) + (confidence is not None)
    size_m = plan_grid.n_cells * plan_grid.cell_size_m
    extent = (0.0, size_m, 0.0, size_m)
    x0, x1, y0, y1 = _crop_m(grids, walk, size_m)

    n_text = 0 if not scores_text else scores_text.count("\n") + 1
    top_in = (0.45 if title else 0.15) + 0.2 * n_text
    bottom_in = 0.7
    right_in = 0.8 if confidence is not None else 0.3
    fig_w, fig_h = _PANEL_IN * n_panels + 0.2 + right_in, _PANEL_IN + top_in + bottom_in
    fig = Figure(figsize=(fig_w, fig_h), dpi=_DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(
        left=0.55 / fig_w,
        right=1 - right_in / fig_w,
        bottom=bottom_in / fig_h,
        top=1 - top_in / fig_h,
        wspace=0.3,
    )
    axes = fig.subplots(1, n_panels, squeeze=False)[0]

    ax = axes[0]
    im = ax.imshow(
        a, origin="lower", extent=extent, cmap="viridis", vmin=0.0, vmax=1.0, interpolation="nearest"
    )
    if walk is not None:
        _draw_walk(ax, walk, PLAN_COLOURS["walk_on_idm"])
    ax.set_aspect("equal")
    ax.set_title("input: inverse-distance map", fontsize=10)
    fig.colorbar(im, cax=ax.inset_axes((1.02, 0.0, 0.035, 1.0)))

    render_grid_ax(axes[1], plan_grid, walk)
    axes[1].set_title("plan", fontsize=10)
    k = 2
    if truth_grid is not None:
        render_grid_ax(axes[k], truth_grid, walk)
        axes[k].set_title("ground truth", fontsize=10)
        k += 1
    if confidence is not None:
        ax = axes[k]
        im = ax.imshow(
            confidence.interior_prob,
            origin="lower",
            extent=extent,
            cmap="Blues",
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
        )
        render_grid_ax(ax, plan_grid, walk, draw_cells=False, wall_lw=1.2, door_lw=2.5)
        ax.set_title("interior probability", fontsize=10)
        fig.colorbar(im, cax=ax.inset_axes((1.02, 0.0, 0.035, 1.0)))

    for i, ax in enumerate(axes):
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))
        ax.set_xlabel("x [m]", fontsize=9)
        if i == 0:
            ax.set_ylabel("y [m]", fontsize=9)
        ax.tick_params(labelsize=8)

    handles: list[Any] = [
        Patch(facecolor=PLAN_COLOURS["in"], edgecolor="#999999", label="interior"),
        Line2D([], [], color=PLAN_COLOURS["wall"], lw=_WALL_LW, label="wall"),
        Line2D([], [], color=PLAN_COLOURS["door"], lw=_DOOR_LW, label="door"),
    ]
    if any(g.furniture.any() for g in grids):
        handles.insert(1, Patch(facecolor=PLAN_COLOURS["furniture"], label="furniture"))
    if walk is not None:
        handles.append(
            Line2D([], [], color=PLAN_COLOURS["walk"], lw=1.5, marker="o", ms=4, label="walk (start •)")
        )
    fig.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=len(handles),
        frameon=False,
        fontsize=9,
    )

    if title:
        fig.suptitle(title, y=1 - 0.1 / fig_h, va="top", fontsize=12)
    if scores_text:
        fig.text(
            0.5,
            1 - (top_in - 0.05) / fig_h,
            scores_text,
            ha="center",
            va="bottom",
            fontsize=9,
            family="monospace",
        )
    p = Path(path)
    fig.savefig(p, dpi=_DPI, format="png")
    return p
