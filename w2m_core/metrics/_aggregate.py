"""Averaging per-room scores into the paper's table (Sec. 7.1, Table 2).

Precision and recall of each element are averaged over the rooms where they are defined (not
``nan``), and the table counts those rooms; F1 is computed from the two averages,
``F1 = 2 P R / (P + R)`` (0 when ``P + R = 0``, ``nan`` when either average is undefined because no
room defines it). The footprint IoU is averaged the same way.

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

from w2m_core.errors import InvalidInputError
from w2m_core.metrics._results import ELEMENTS, ElementScores, RoomScores, ScoreTable

__all__ = ["aggregate_scores", "f1_from_averages"]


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
