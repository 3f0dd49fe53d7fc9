"""Paper-style precision, recall and F1 of interior space, doors and furniture (Walk2Map Sec. 7.1).

Definitions
-----------
*Cells (interior, furniture).* The interior map is ``I^in`` (cells labelled IN or FURN), the furniture
map the FURN cells. A true cell is *found* when a predicted cell of the same map has its centre within
``tol_m`` (0.25 m = 1 cell, i.e. the cell itself or one of its 4 neighbours); a predicted cell is
*correct* when a true cell lies within ``tol_m`` of it::

    P = |{p in pred : d(p, truth) <= tol}| / |pred|        R = |{t in truth : d(t, pred) <= tol}| / |truth|

*Doors.* A door is a maximal straight run of DOOR segments (:func:`w2m_core.grid.door_segments`). The
distance between a true and a predicted door is the minimum Euclidean distance between their line
segments; a predicted door is correct when some true door lies within ``tol_m`` (plus 1e-9 m for
floating point), a true door is found when some predicted door lies within ``tol_m``.

*Footprint IoU.* ``|pred_in & true_in| / |pred_in | true_in|`` on the interior maps, no tolerance.

*Undefined values.* A precision with nothing predicted (empty prediction), a recall with nothing true
(empty ground truth) and an IoU with both maps empty are ``nan``. :func:`aggregate_scores` averages each
column over the rooms where it is defined and reports how many rooms that was; F1 is computed from the
averaged precision and recall, ``F1 = 2 P R / (P + R)`` (0 when ``P + R = 0``, ``nan`` when either
average is undefined because no room defines it).

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 7.1 (metrics) and 7.2 (bounding-box alignment of
measured walks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.affinity import translate
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError
from w2m_core.grid import cell_centres_m, door_segments, footprint_polygon, mask_to_polygons
from w2m_core.types import Cell, FloorPlanGrid, Plan

#: Floating-point slack added to every distance tolerance, metres.
EPS_M = 1e-9
#: Largest common grid :func:`score_plan_features` builds (cells per side).
MAX_SCORING_CELLS = 4096

ELEMENTS = ("interior", "doors", "furniture")


@dataclass(frozen=True, slots=True)
class RoomScores:
    """Scores of one predicted room against its ground truth.

    Every value is in [0, 1], or ``nan`` when undefined (see the module docstring): a precision
    when nothing was predicted, a recall when nothing is true, the IoU when both maps are empty.

    Attributes
    ----------
    interior_p, interior_r : precision and recall of interior cells (IN or FURN), 1-cell tolerance.
    door_p, door_r : precision and recall of doors, 0.25 m segment-distance tolerance.
    furniture_p, furniture_r : precision and recall of furniture cells, 1-cell tolerance.
    footprint_iou : intersection over union of the interior maps, no tolerance.
    """

    interior_p: float
    interior_r: float
    door_p: float
    door_r: float
    furniture_p: float
    furniture_r: float
    footprint_iou: float

    def to_dict(self) -> dict[str, float | None]:
        """Plain values, ``nan`` written as ``None`` (JSON-safe)."""
        return {f.name: _json_float(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True, slots=True)
class ElementScores:
    """One row of a :class:`ScoreTable`.

    Attributes
    ----------
    element : "interior", "doors" or "furniture".
    precision, recall : averages over the rooms where each is defined (``nan`` if none is).
    f1 : ``2 P R / (P + R)`` of those averages.
    n_rooms_precision, n_rooms_recall : how many rooms entered each average.
    """

    element: str
    precision: float
    recall: float
    f1: float
    n_rooms_precision: int
    n_rooms_recall: int

    def to_dict(self) -> dict[str, Any]:
        """Plain values, ``nan`` written as ``None``."""
        return {
            "element": self.element,
            "precision": _json_float(self.precision),
            "recall": _json_float(self.recall),
            "f1": _json_float(self.f1),
            "n_rooms_precision": self.n_rooms_precision,
            "n_rooms_recall": self.n_rooms_recall,
        }


@dataclass(frozen=True, slots=True)
class ScoreTable:
    """The paper's Table 2 for one method, plus the mean footprint IoU.

    Attributes
    ----------
    method : name of the method scored.
    n_rooms : rooms scored.
    interior, doors, furniture : one row per floor-plan element.
    footprint_iou : mean footprint IoU over the rooms where it is defined.
    n_rooms_iou : how many rooms entered that mean.
    """

    method: str
    n_rooms: int
    interior: ElementScores
    doors: ElementScores
    furniture: ElementScores
    footprint_iou: float
    n_rooms_iou: int

    @property
    def rows(self) -> tuple[ElementScores, ElementScores, ElementScores]:
        """The three rows in table order (interior, doors, furniture)."""
        return (self.interior, self.doors, self.furniture)

    def row(self, element: str) -> ElementScores:
        """The row of ``element`` ("interior", "doors" or "furniture")."""
        for r in self.rows:
            if r.element == element:
                return r
        raise InvalidInputError(f"unknown element {element!r}; use one of {', '.join(ELEMENTS)}")

    def to_markdown(self) -> str:
        """A Markdown table: one row per element, then the footprint IoU.

        The last column counts the rooms that entered the precision / recall averages; rooms where
        a value is undefined (nothing predicted, nothing true) are left out of that average.
        """
        lines = [
            f"**{self.method}** ({self.n_rooms} rooms)",
            "",
            "| Element | Prec. | Rec. | F1 | rooms (P / R) |",
            "|---|---|---|---|---|",
        ]
        for r in self.rows:
            lines.append(
                f"| {r.element.capitalize()} | {_fmt(r.precision)} | {_fmt(r.recall)} | {_fmt(r.f1)} "
                f"| {r.n_rooms_precision} / {r.n_rooms_recall} |"
            )
        lines.append(f"| Footprint IoU | {_fmt(self.footprint_iou)} | | | {self.n_rooms_iou} |")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """Plain nested values (JSON-safe, ``nan`` as ``None``)."""
        return {
            "method": self.method,
            "n_rooms": self.n_rooms,
            "rows": [r.to_dict() for r in self.rows],
            "footprint_iou": _json_float(self.footprint_iou),
            "n_rooms_iou": self.n_rooms_iou,
        }


def _fmt(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.3f}"


def _json_float(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


# --------------------------------------------------------------------------------------------------
# Cells


def _tolerance_offsets(tol_m: float, cell_size_m: float) -> list[tuple[int, int]]:
    """Cell offsets (di, dj) whose centre distance is at most ``tol_m``."""
    r = math.floor(tol_m / cell_size_m + 1e-9)
    out = []
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            if math.hypot(di, dj) * cell_size_m <= tol_m + EPS_M:
                out.append((di, dj))
    return out


def _dilate(mask: NDArray[np.bool_], offsets: Sequence[tuple[int, int]]) -> NDArray[np.bool_]:
    """Cells with a set cell at one of ``offsets`` (no wrap-around at the border)."""
    h, w = mask.shape
    out = np.zeros_like(mask)
    for di, dj in offsets:
        if abs(di) >= h or abs(dj) >= w:
            continue
        out[max(0, di) : h + min(0, di), max(0, dj) : w + min(0, dj)] |= mask[
            max(0, -di) : h + min(0, -di), max(0, -dj) : w + min(0, -dj)
        ]
    return out


def cell_precision_recall(
    pred: NDArray[np.bool_], truth: NDArray[np.bool_], cell_size_m: float = 0.25, tol_m: float = 0.25
) -> tuple[float, float]:
    """Precision and recall of a cell map with a distance tolerance.

    Parameters
    ----------
    pred, truth : (n, n) bool maps on the same grid.
    cell_size_m : side of a cell, metres.
    tol_m : a cell counts as matched when a cell of the other map has its centre within ``tol_m``.

    Returns
    -------
    precision, recall : ``nan`` when ``pred`` (respectively ``truth``) is empty.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.zeros((4, 4), bool); t[1, 1] = True
    >>> p = np.zeros((4, 4), bool); p[1, 2] = True; p[3, 3] = True
    >>> cell_precision_recall(p, t)
    (0.5, 1.0)
    """
    p = np.asarray(pred, dtype=bool)
    t = np.asarray(truth, dtype=bool)
    if p.shape != t.shape or p.ndim != 2:
        raise InvalidInputError(f"maps have shapes {p.shape} and {t.shape}; expected the same (n, n)")
    offs = _tolerance_offsets(tol_m, cell_size_m)
    n_p, n_t = int(p.sum()), int(t.sum())
    prec = float(np.count_nonzero(p & _dilate(t, offs))) / n_p if n_p else math.nan
    rec = float(np.count_nonzero(t & _dilate(p, offs))) / n_t if n_t else math.nan
    return prec, rec


def mask_iou(pred: NDArray[np.bool_], truth: NDArray[np.bool_]) -> float:
    """Intersection over union of two boolean maps; ``nan`` when both are empty."""
    p = np.asarray(pred, dtype=bool)
    t = np.asarray(truth, dtype=bool)
    union = int(np.count_nonzero(p | t))
    return float(np.count_nonzero(p & t)) / union if union else math.nan


# --------------------------------------------------------------------------------------------------
# Doors


def door_precision_recall(
    pred_doors: Sequence[BaseGeometry], true_doors: Sequence[BaseGeometry], tol_m: float = 0.25
) -> tuple[float, float]:
    """Precision and recall of doors matched by segment distance.

    Parameters
    ----------
    pred_doors, true_doors : door lines (shapely ``LineString``), metres, same frame. Empty
        geometries are ignored.
    tol_m : a door matches when the minimum distance between the two lines is at most ``tol_m``.

    Returns
    -------
    precision : fraction of predicted doors within ``tol_m`` of some true door (``nan`` if none
        predicted).
    recall : fraction of true doors within ``tol_m`` of some predicted door (``nan`` if none true).

    Examples
    --------
    >>> from shapely.geometry import LineString
    >>> t = [LineString([(0, 0), (1, 0)])]
    >>> door_precision_recall([LineString([(0, 0.25), (1, 0.25)]), LineString([(5, 5), (6, 5)])], t)
    (0.5, 1.0)
    """
    p = np.array([g for g in pred_doors if g is not None and not g.is_empty], dtype=object)
    t = np.array([g for g in true_doors if g is not None and not g.is_empty], dtype=object)
    if p.size == 0 or t.size == 0:
        return (0.0 if p.size else math.nan), (0.0 if t.size else math.nan)
    close = shapely.distance(p[:, None], t[None, :]) <= tol_m + EPS_M
    return float(close.any(axis=1).mean()), float(close.any(axis=0).mean())


# --------------------------------------------------------------------------------------------------
# Rooms


def _score_maps(
    pred_in: NDArray[np.bool_],
    pred_furn: NDArray[np.bool_],
    true_in: NDArray[np.bool_],
    true_furn: NDArray[np.bool_],
    pred_doors: Sequence[BaseGeometry],
    true_doors: Sequence[BaseGeometry],
    cell_size_m: float,
    tol_m: float,
) -> RoomScores:
    ip, ir = cell_precision_recall(pred_in, true_in, cell_size_m, tol_m)
    fp, fr = cell_precision_recall(pred_furn, true_furn, cell_size_m, tol_m)
    dp, dr = door_precision_recall(pred_doors, true_doors, tol_m)
    return RoomScores(ip, ir, dp, dr, fp, fr, mask_iou(pred_in, true_in))


def score_grids(pred: FloorPlanGrid, truth: FloorPlanGrid, tol_m: float = 0.25) -> RoomScores:
    """Score a predicted grid against the true grid of the same room (paper Sec. 7.1).

    Parameters
    ----------
    pred, truth : grids of the same size and cell size, in the same grid frame.
    tol_m : match tolerance for cells (centre distance) and doors (segment distance), metres.

    Returns
    -------
    RoomScores; ``nan`` where a value is undefined (see the module docstring).

    Raises
    ------
    InvalidInputError
        If the grids differ in size or cell size.
    """
    if pred.n_cells != truth.n_cells or not math.isclose(pred.cell_size_m, truth.cell_size_m):
        raise InvalidInputError(
            f"prediction is {pred.n_cells} cells of {pred.cell_size_m} m, ground truth {truth.n_cells} "
            f"cells of {truth.cell_size_m} m; score grids of the same shape (or use score_plan_features)"
        )
    if not tol_m >= 0:
        raise InvalidInputError(f"tol_m={tol_m}; it must be >= 0")
    return _score_maps(
        pred.interior,
        pred.cells == Cell.FURN,
        truth.interior,
        truth.cells == Cell.FURN,
        door_segments(pred),
        door_segments(truth),
        truth.cell_size_m,
        tol_m,
    )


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
    return _score_maps(pred_in, pred_furn, true_in, true_furn, pred_doors, true_doors, c, tol_m)


# --------------------------------------------------------------------------------------------------
# Tables


def _mean_defined(values: NDArray[np.float64]) -> tuple[float, int]:
    ok = ~np.isnan(values)
    k = int(ok.sum())
    return (float(values[ok].mean()) if k else math.nan), k


def f1_from_averages(precision: float, recall: float) -> float:
    """``2 P R / (P + R)``; 0 when both are 0, ``nan`` when either is ``nan``.

    Examples
    --------
    >>> f1_from_averages(0.5, 1.0)
    0.6666666666666666
    """
    if math.isnan(precision) or math.isnan(recall):
        return math.nan
    s = precision + recall
    return 2.0 * precision * recall / s if s > 0 else 0.0


def aggregate_scores(scores: Sequence[RoomScores], method: str) -> ScoreTable:
    """Average per-room scores into the paper's table.

    Precision and recall of each element are averaged over the rooms where they are defined
    (rooms with ``nan`` are left out of that average and the row counts the rooms used); F1 is
    computed from the two averages, not averaged itself.

    Parameters
    ----------
    scores : per-room scores, at least one.
    method : name of the method, shown in the table.

    Raises
    ------
    InvalidInputError
        If ``scores`` is empty.
    """
    if len(scores) == 0:
        raise InvalidInputError("no room scores to aggregate; score at least one room")
    a = np.array(
        [
            [s.interior_p, s.interior_r, s.door_p, s.door_r, s.furniture_p, s.furniture_r, s.footprint_iou]
            for s in scores
        ],
        dtype=np.float64,
    )
    rows = []
    for k, element in enumerate(ELEMENTS):
        p, n_p = _mean_defined(a[:, 2 * k])
        r, n_r = _mean_defined(a[:, 2 * k + 1])
        rows.append(ElementScores(element, p, r, f1_from_averages(p, r), n_p, n_r))
    iou, n_iou = _mean_defined(a[:, 6])
    return ScoreTable(method, len(scores), rows[0], rows[1], rows[2], iou, n_iou)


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
