"""Paper-style evaluation: precision, recall and F1 of interior, doors and furniture (Sec. 7.1).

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

Modules: ``_matching`` (cells, doors and IoU with a tolerance), ``_grid`` (:func:`score_grids`),
``_plan`` (:func:`score_plan`, :func:`score_plan_features`: vector plans on a common raster),
``_aggregate`` (:func:`aggregate_scores`) and ``_results`` (the score containers).

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 7.1 (metrics) and 7.2 (bounding-box alignment of
measured walks).
"""

from w2m_core.metrics._aggregate import aggregate_scores, f1_from_averages
from w2m_core.metrics._grid import score_grids
from w2m_core.metrics._matching import cell_precision_recall, door_precision_recall, mask_iou
from w2m_core.metrics._plan import score_plan, score_plan_features
from w2m_core.metrics._results import ELEMENTS, ElementScores, RoomScores, ScoreTable

__all__ = [
    "ELEMENTS",
    "ElementScores",
    "RoomScores",
    "ScoreTable",
    "aggregate_scores",
    "cell_precision_recall",
    "door_precision_recall",
    "f1_from_averages",
    "mask_iou",
    "score_grids",
    "score_plan",
    "score_plan_features",
]
