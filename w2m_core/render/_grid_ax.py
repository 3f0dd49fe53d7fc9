"""One labelled grid (cells, walls, doors) and walks drawn on a matplotlib ``Axes``.

Drawing conventions: free interior cells light blue, furniture cells orange, outside cells light grey;
walls as thick near-black lines and doors as thick green lines, drawn segment by segment from
``seg_h`` / ``seg_v``; a walk as a thin polyline of its own with a dot at its start.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.render._style import DOOR_LW, PLAN_COLOURS, WALK_LW, WALL_LW
from w2m_core.types import FloorPlanGrid, Seg, Walk

__all__ = ["check_walk_xy", "draw_walk", "render_grid_ax", "segments_m"]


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


def segments_m(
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


def check_walk_xy(walk: NDArray[np.float64] | Walk | None, name: str = "walk") -> NDArray[np.float64] | None:
    """``walk`` as a (k, 2) float64 array of grid-frame metres (``None`` stays ``None``).

    Raises
    ------
    InvalidInputError
        Not (k, 2) with k >= 1, or a sample is NaN or inf.
    """
    if walk is None:
        return None
    xy = np.asarray(walk.xy_m if isinstance(walk, Walk) else walk, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
        raise InvalidInputError(f"{name} has shape {xy.shape}, expected (k, 2) grid-frame metres")
    if not np.all(np.isfinite(xy)):
        raise InvalidInputError(f"{name} contains NaN or inf")
    return xy


def draw_walk(
    ax: Axes, xy: NDArray[np.float64], colour: str, *, gid: str | None = None, dashed: bool = False
) -> None:
    """One walk: its own polyline (never joined to another walk) and a dot at its start."""
    (line,) = ax.plot(
        xy[:, 0],
        xy[:, 1],
        color=colour,
        lw=WALK_LW * (1.4 if dashed else 1.0),
        ls=(0, (4, 2)) if dashed else "-",
        alpha=0.9,
        zorder=5,
        solid_joinstyle="round",
    )
    (start,) = ax.plot(xy[:1, 0], xy[:1, 1], "o", color=colour, ms=4, zorder=6)
    if gid is not None:
        line.set_gid(gid)
        start.set_gid(f"{gid}-start")


def render_grid_ax(
    ax: Axes,
    grid: FloorPlanGrid,
    walk: NDArray[np.float64] | Walk | None = None,
    *,
    draw_cells: bool = True,
    draw_doors: bool = True,
    wall_lw: float = WALL_LW,
    door_lw: float = DOOR_LW,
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
    draw_doors : draw the door segments; off, walls only (under a door-confidence layer).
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
    walls = segments_m(grid.seg_h == Seg.WALL, grid.seg_v == Seg.WALL, grid.cell_size_m)
    if len(walls):
        ax.add_collection(
            LineCollection(
                list(walls), colors=PLAN_COLOURS["wall"], linewidths=wall_lw, capstyle="projecting", zorder=3
            ),
            autolim=False,
        )
    doors = segments_m(grid.seg_h == Seg.DOOR, grid.seg_v == Seg.DOOR, grid.cell_size_m)
    if draw_doors and len(doors):
        ax.add_collection(
            LineCollection(
                list(doors), colors=PLAN_COLOURS["door"], linewidths=door_lw, capstyle="butt", zorder=4
            ),
            autolim=False,
        )
    xy = check_walk_xy(walk)
    if xy is not None:
        draw_walk(ax, xy, PLAN_COLOURS["walk"])
    ax.set_aspect("equal")
