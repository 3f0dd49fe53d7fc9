"""Element matching with a distance tolerance: cells, doors, and the footprint IoU (paper Sec. 7.1).

*Cells.* A true cell is *found* when a predicted cell of the same map has its centre within
``tol_m`` (0.25 m = 1 cell: the cell itself or one of its 4 neighbours); a predicted cell is
*correct* when a true cell lies within ``tol_m`` of it::

    P = |{p in pred : d(p, truth) <= tol}| / |pred|        R = |{t in truth : d(t, pred) <= tol}| / |truth|

*Doors.* The distance between a true and a predicted door is the minimum Euclidean distance between
their line segments; a predicted door is correct when some true door lies within ``tol_m`` (plus
``EPS_M`` for floating point), a true door is found when some predicted door lies within ``tol_m``.

*IoU.* ``|pred & truth| / |pred | truth|`` on two cell maps, no tolerance.

A precision with nothing predicted and a recall with nothing true are ``nan``, and so is an IoU with
both maps empty.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 7.1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError

__all__ = ["EPS_M", "cell_precision_recall", "door_precision_recall", "mask_iou"]

#: Floating-point slack added to every distance tolerance, metres.
EPS_M = 1e-9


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
