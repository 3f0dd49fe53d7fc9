"""Scores of vector plans (footprint polygon, door lines, furniture) against ground truth (Sec. 7.1).

Both plans' footprints and furniture are rasterised onto one common grid in their shared metric
frame (cells on the lattice of multiples of ``cell_size_m``, a cell set when its centre lies inside
the geometry) and scored as grids (:func:`w2m_core.metrics.score_grids`); doors are matched as lines.
``align="bbox_centre"`` first translates the prediction so that the centres of the two footprints'
bounding boxes coincide, as the paper does for measured walks (Sec. 7.2).

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 7.1 (metrics) and 7.2 (bounding-box alignment of
measured walks).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.affinity import translate
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError
from w2m_core.grid import cell_centres_m, door_segments, footprint_polygon, mask_to_polygons
from w2m_core.metrics._grid import score_maps
from w2m_core.metrics._results import RoomScores
from w2m_core.types import FloorPlanGrid, Plan

__all__ = ["MAX_SCORING_CELLS", "score_plan", "score_plan_features"]

#: Largest common grid :func:`score_plan_features` builds (cells per side).
MAX_SCORING_CELLS = 4096


def _bbox_centre(geom: BaseGeometry) -> tuple[float, float]:
    x0, y0, x1, y1 = geom.bounds
    return (x0 + x1) / 2.0, (y0 + y1) / 2.0


def _rasterise(
    geom: BaseGeometry, centres_x: NDArray[np.float64], centres_y: NDArray[np.float64]
) -> NDArray[np.bool_]:
    if geom is None or geom.is_empty:
        return np.zeros(centres_x.shape, dtype=bool)
    return np.asarray(shapely.contains_xy(geom, centres_x, centres_y), dtype=bool)


def score_plan_features(
    pred_footprint: Polygon,
    pred_doors: Sequence[LineString],
    pred_furniture: BaseGeometry,
    true_footprint: Polygon,
    true_doors: Sequence[LineString],
    true_furniture: BaseGeometry,
    cell_size_m: float = 0.25,
    align: Literal["none", "bbox_centre"] = "none",
    tol_m: float = 0.25,
) -> RoomScores:
    """Score vector plan features against ground-truth features, in any common metric frame.

    Footprints and furniture of both plans are rasterised onto one common grid that covers both:
    square cells of ``cell_size_m`` on the lattice of multiples of ``cell_size_m`` (so plans
    vectorised from a grid in the grid frame land on their own cells), a cell being set when its
    centre lies inside the geometry. The interior map is footprint OR furniture, the furniture map
    the furniture. Doors are scored directly by line distance. Scores then follow
    :func:`score_grids`.

    Parameters
    ----------
    pred_footprint, pred_doors, pred_furniture : the prediction (polygon, door lines, furniture
        polygons; empty geometries allowed), metres.
    true_footprint, true_doors, true_furniture : the ground truth, same units.
    cell_size_m : raster cell size, metres.
    align : ``"none"`` scores in the given frames; ``"bbox_centre"`` first translates the whole
        prediction so that the centre of its footprint's bounding box falls on the ground truth's
        (as the paper does for measured walks); skipped when either footprint is empty.
    tol_m : match tolerance, metres.

    Returns
    -------
    RoomScores.

    Raises
    ------
    InvalidInputError
        For a bad ``align`` or ``cell_size_m``, or if the plans span more than
        ``MAX_SCORING_CELLS`` cells (align them first).
    """
    if align not in ("none", "bbox_centre"):
        raise InvalidInputError(f"align={align!r}; use 'none' or 'bbox_centre'")
    if not cell_size_m > 0:
        raise InvalidInputError(f"cell_size_m={cell_size_m}; it must be positive")
    if not tol_m >= 0:
        raise InvalidInputError(f"tol_m={tol_m}; it must be >= 0")
    pred_doors = [g for g in pred_doors if g is not None and not g.is_empty]
    true_doors = [g for g in true_doors if g is not None and not g.is_empty]
    empty = Polygon()
    pred_furniture = empty if pred_furniture is None else pred_furniture
    true_furniture = empty if true_furniture is None else true_furniture
    if align == "bbox_centre" and not pred_footprint.is_empty and not true_footprint.is_empty:
        (px, py), (tx, ty) = _bbox_centre(pred_footprint), _bbox_centre(true_footprint)
        dx, dy = tx - px, ty - py
        pred_footprint = translate(pred_footprint, dx, dy)
        pred_furniture = translate(pred_furniture, dx, dy)
        pred_doors = [translate(g, dx, dy) for g in pred_doors]

    areas = [g for g in (pred_footprint, pred_furniture, true_footprint, true_furniture) if not g.is_empty]
    c = float(cell_size_m)
    if areas:
        b = np.array([g.bounds for g in areas])
        lo = np.floor(b[:, :2].min(axis=0) / c + 1e-9) - 1.0
        hi = np.ceil(b[:, 2:].max(axis=0) / c - 1e-9) + 1.0
        n = int(max(hi - lo))
    else:
        lo, n = np.zeros(2), 1
    if n > MAX_SCORING_CELLS:
        raise InvalidInputError(
            f"the two plans span {n} cells of {c} m; they are probably in different frames. "
            "Transform them into one frame or use align='bbox_centre'"
        )
    centres = cell_centres_m(n, c)
    cx = centres[..., 0] + lo[0] * c
    cy = centres[..., 1] + lo[1] * c
    pred_furn = _rasterise(pred_furniture, cx, cy)
    true_furn = _rasterise(true_furniture, cx, cy)
    pred_in = _rasterise(pred_footprint, cx, cy) | pred_furn
    true_in = _rasterise(true_footprint, cx, cy) | true_furn
    return score_maps(pred_in, pred_furn, true_in, true_furn, pred_doors, true_doors, c, tol_m)


def score_plan(
    plan: Plan, truth: FloorPlanGrid, align: Literal["none", "bbox_centre"] = "none", tol_m: float = 0.25
) -> RoomScores:
    """Score a plan against a ground-truth grid whose frame is the plan's walk frame.

    The truth's footprint, doors and furniture are vectorised and compared with
    :func:`score_plan_features` (use ``align="bbox_centre"`` for walks with odometry errors).
    """
    return score_plan_features(
        plan.footprint,
        plan.doors,
        plan.furniture,
        footprint_polygon(truth),
        door_segments(truth),
        mask_to_polygons(truth.furniture, truth.cell_size_m),
        cell_size_m=truth.cell_size_m,
        align=align,
        tol_m=tol_m,
    )
