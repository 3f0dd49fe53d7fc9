"""Scores of a predicted grid against the true grid of the same room (paper Sec. 7.1).

The interior map is the cells labelled IN or FURN, the furniture map the FURN cells, and the doors
the maximal straight runs of DOOR segments (:func:`w2m_core.grid.door_segments`); each is matched
with :mod:`w2m_core.metrics._matching` and the footprint IoU is taken on the interior maps.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 7.1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError
from w2m_core.grid import door_segments
from w2m_core.metrics._matching import cell_precision_recall, door_precision_recall, mask_iou
from w2m_core.metrics._results import RoomScores
from w2m_core.types import Cell, FloorPlanGrid

__all__ = ["score_grids", "score_maps"]


def score_maps(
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
    RoomScores; ``nan`` where a value is undefined (see :mod:`w2m_core.metrics`).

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
    return score_maps(
        pred.interior,
        pred.cells == Cell.FURN,
        truth.interior,
        truth.cells == Cell.FURN,
        door_segments(pred),
        door_segments(truth),
        truth.cell_size_m,
        tol_m,
    )
