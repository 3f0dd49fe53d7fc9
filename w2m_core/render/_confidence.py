"""Confidence panels: interior probability, door confidence and furniture confidence, all on [0, 1].

The door panel colours every segment the network thought a door (per-segment probability, thin)
and every door of the plan (its confidence, thick, labelled); the furniture panel shows the per-cell
furniture probability and outlines every furniture polygon of the plan, labelled with its confidence
(filled with it when there are no per-cell probabilities). Each returns the colour mapping for the
panel's colour bar.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib import patheffects as pe
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import Normalize
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from numpy.typing import NDArray
from shapely.geometry import Polygon

from w2m_core.render._grid_ax import render_grid_ax
from w2m_core.render._scene import PlanScene
from w2m_core.render._style import CMAPS

__all__ = ["draw_door_confidence", "draw_furniture_confidence", "draw_interior_probability"]

_MIN_DOOR_PROB = 0.05  # thinner segment probabilities are not drawn


def _mappable(kind: str) -> ScalarMappable:
    return ScalarMappable(norm=Normalize(0.0, 1.0), cmap=colormaps[CMAPS[kind]])


def _extent(scene: PlanScene) -> tuple[float, float, float, float]:
    size_m = scene.plan_grid.n_cells * scene.plan_grid.cell_size_m
    return (0.0, size_m, 0.0, size_m)


def _label(ax: Axes, x: float, y: float, value: float) -> None:
    ax.text(
        x,
        y,
        f"{value:.2f}",
        fontsize=7,
        ha="center",
        va="center",
        zorder=9,
        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "#555555", "lw": 0.5, "alpha": 0.85},
    )


def draw_interior_probability(ax: Axes, scene: PlanScene) -> ScalarMappable:
    """The per-cell interior probability with the plan's walls and doors over it."""
    assert scene.confidence is not None
    im = ax.imshow(
        scene.confidence.interior_prob,
        origin="lower",
        extent=_extent(scene),
        cmap=CMAPS["interior"],
        vmin=0.0,
        vmax=1.0,
        interpolation="nearest",
    )
    render_grid_ax(ax, scene.plan_grid, draw_cells=False, wall_lw=1.2, door_lw=2.5)
    return im


def _segment_probabilities(scene: PlanScene) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(m, 2, 2) grid-frame segments whose door probability reaches the threshold, and those (m,)."""
    assert scene.confidence is not None
    c = scene.plan_grid.cell_size_m
    ph = np.asarray(scene.confidence.door_prob_h, np.float64)
    pv = np.asarray(scene.confidence.door_prob_v, np.float64)
    ih, jh = np.nonzero(ph >= _MIN_DOOR_PROB)
    iv, jv = np.nonzero(pv >= _MIN_DOOR_PROB)
    h = np.stack([np.c_[jh * c, ih * c], np.c_[(jh + 1) * c, ih * c]], axis=1)
    v = np.stack([np.c_[jv * c, iv * c], np.c_[jv * c, (iv + 1) * c]], axis=1)
    segs = np.concatenate([h, v]).astype(np.float64).reshape(-1, 2, 2)
    return segs, np.concatenate([ph[ih, jh], pv[iv, jv]])


def _interior_centre(scene: PlanScene) -> NDArray[np.float64]:
    rows, cols = np.nonzero(scene.plan_grid.interior)
    c = scene.plan_grid.cell_size_m
    if not rows.size:
        return np.full(2, scene.plan_grid.n_cells * c / 2)
    return np.array([(cols.mean() + 0.5) * c, (rows.mean() + 0.5) * c])


def _label_points(
    anchors: list[NDArray[np.float64]], centre: NDArray[np.float64], step_m: float = 0.5
) -> list[NDArray[np.float64]]:
    """Label positions: each anchor pushed outwards from ``centre``, further while it is near another."""
    out: list[NDArray[np.float64]] = []
    for a in anchors:
        d = a - centre
        u = d / n if (n := float(np.hypot(*d))) > 0 else np.array([0.0, 1.0])
        p = a + step_m * u
        for _ in range(4):
            if all(float(np.hypot(*(p - q))) >= 0.7 for q in out):
                break
            p = p + step_m * u
        out.append(p)
    return out


def draw_door_confidence(ax: Axes, scene: PlanScene) -> ScalarMappable:
    """Door probabilities per segment (thin) and the plan's doors by their confidence (thick)."""
    sm = _mappable("door")
    render_grid_ax(ax, scene.plan_grid, draw_cells=False, draw_doors=False, wall_lw=1.0)
    ax.imshow(
        scene.plan_grid.interior,
        origin="lower",
        extent=_extent(scene),
        cmap="Greys",
        vmin=0.0,
        vmax=6.0,
        interpolation="nearest",
        zorder=0,
    )
    if scene.confidence is not None:
        segs, probs = _segment_probabilities(scene)
        if len(segs):
            lc = LineCollection(list(segs), cmap=sm.cmap, norm=sm.norm, linewidths=2.5, zorder=2)
            lc.set_array(probs)
            lc.set_gid("door-segment-probability")
            ax.add_collection(lc, autolim=False)
    doors = scene.doors or ()
    if doors:
        lines = [np.asarray(d.coords, np.float64) for d in doors]
        lc = LineCollection(lines, cmap=sm.cmap, norm=sm.norm, linewidths=5.0, capstyle="butt", zorder=6)
        lc.set_array(np.asarray(scene.door_confidences, np.float64))
        lc.set_path_effects([pe.Stroke(linewidth=7.0, foreground="#1b1b1b"), pe.Normal()])
        lc.set_gid("door-confidence")
        ax.add_collection(lc, autolim=False)
        placed = _label_points([line.mean(axis=0) for line in lines], _interior_centre(scene))
        for xy, conf in zip(placed, scene.door_confidences, strict=True):
            _label(ax, float(xy[0]), float(xy[1]), conf)
    return sm


def _polygon_path(poly: Polygon) -> MplPath:
    rings = [np.asarray(poly.exterior.coords, np.float64)]
    rings += [np.asarray(r.coords, np.float64) for r in poly.interiors]
    return MplPath.make_compound_path(*(MplPath(r, closed=True) for r in rings))


def draw_furniture_confidence(ax: Axes, scene: PlanScene) -> ScalarMappable:
    """The per-cell furniture probability and the plan's furniture outlined with its confidence."""
    sm = _mappable("furniture")
    if scene.confidence is not None:
        ax.imshow(
            scene.confidence.furniture_prob,
            origin="lower",
            extent=_extent(scene),
            cmap=CMAPS["furniture"],
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
            zorder=1,
        )
    render_grid_ax(ax, scene.plan_grid, draw_cells=False, draw_doors=False, wall_lw=1.0)
    polys = [p for p in scene.furniture or () if not p.is_empty]
    confs = [
        c for p, c in zip(scene.furniture or (), scene.furniture_confidences, strict=True) if not p.is_empty
    ]
    if polys:
        patches = PatchCollection([PathPatch(_polygon_path(p)) for p in polys], zorder=5)
        patches.set_edgecolor("#1b1b1b")
        patches.set_linewidth(1.2)
        if scene.confidence is None:  # the polygons carry the only confidences: fill them with it
            patches.set_cmap(sm.cmap)
            patches.set_norm(sm.norm)
            patches.set_array(np.asarray(confs, np.float64))
        else:
            patches.set_facecolor("none")
        patches.set_gid("furniture-confidence")
        ax.add_collection(patches, autolim=False)
        for p, conf in zip(polys, confs, strict=True):
            pt = p.representative_point()
            _label(ax, float(pt.x), float(pt.y), conf)
    ax.set_aspect("equal")
    return sm
