"""The panel of the walks a plan did not fuse: each in its own frame, side by side, never in the room.

A walk left out of the fusion (its registration was ambiguous) has only a guessed pose, so it is not
drawn over the plan: each is centred on its own bounding box, laid out left to right 1 m apart,
dashed in its own colour and labelled with its number, score and margin.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from numpy.typing import NDArray

from w2m_core.render._grid_ax import draw_walk
from w2m_core.render._marks import add_scale_bar
from w2m_core.render._scene import PlanScene
from w2m_core.render._style import CROP_MARGIN_M, PLAN_COLOURS, walk_gid

__all__ = ["draw_walks_not_fused", "lay_out_side_by_side"]

_GAP_M = 1.0


def lay_out_side_by_side(
    walks: list[NDArray[np.float64]], gap_m: float = _GAP_M
) -> list[NDArray[np.float64]]:
    """The walks moved (not turned) so that their bounding boxes sit left to right, centred on y = 0.

    >>> a, b = np.array([[0.0, 0.0], [2.0, 1.0]]), np.array([[5.0, 5.0], [6.0, 5.0]])
    >>> [w.tolist() for w in lay_out_side_by_side([a, b], gap_m=1.0)]
    [[[0.0, -0.5], [2.0, 0.5]], [[3.0, 0.0], [4.0, 0.0]]]
    """
    out: list[NDArray[np.float64]] = []
    x = 0.0
    for xy in walks:
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        out.append(xy - np.array([lo[0] - x, (lo[1] + hi[1]) / 2]))
        x += float(hi[0] - lo[0]) + gap_m
    return out


def _label(scene: PlanScene, k: int) -> str:
    text = f"walk {k + 1}"
    if scene.scores is not None and scene.margins is not None:
        margin = scene.margins[k]
        m = f"{margin:.3f}" if math.isfinite(margin) else "-"
        text += f"\nscore {scene.scores[k]:.2f}\nmargin {m}"
    return text


def draw_walks_not_fused(ax: Axes, scene: PlanScene) -> None:
    """Draw ``scene``'s walks that were not fused, each its own dashed polyline, with a scale bar.

    The view is a square around them; data units are metres of the walks' own frames (moved).
    """
    drawn = scene.walks_drawn(fused=False)
    colour = PLAN_COLOURS["walk_not_fused"]
    placed = lay_out_side_by_side([xy for _, xy in drawn])
    for (k, _), xy in zip(drawn, placed, strict=True):
        draw_walk(ax, xy, colour, gid=walk_gid(k, fused=False), dashed=True)
        ax.text(
            float(xy[:, 0].mean()),
            float(xy[:, 1].max()) + 0.3,
            _label(scene, k),
            ha="center",
            va="bottom",
            fontsize=7,
            color=colour,
        )
    missing = len([1 for xy, f in zip(scene.walks, scene.fused, strict=True) if xy is None and not f])
    if missing:
        ax.text(0.5, 0.06, f"{missing} not at hand", transform=ax.transAxes, ha="center", fontsize=8)
    if placed:
        pts = np.concatenate(placed)
        lo, hi = pts.min(axis=0) - CROP_MARGIN_M, pts.max(axis=0) + CROP_MARGIN_M
        hi[1] += 1.2  # room for the labels
    else:
        lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    centre, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    ax.set_xlim(float(centre[0] - half), float(centre[0] + half))
    ax.set_ylim(float(centre[1] - half), float(centre[1] + half))
    ax.set_aspect("equal")
    ax.set_facecolor("#f7f3fa")
    add_scale_bar(ax, 2 * half)
