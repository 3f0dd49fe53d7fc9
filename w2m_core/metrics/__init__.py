"""Paper-style evaluation: precision, recall and F1 of interior, doors and furniture (Sec. 7.1)."""

from w2m_core.metrics._scores import (
    ELEMENTS,
    ElementScores,
    RoomScores,
    ScoreTable,
    aggregate_scores,
    cell_precision_recall,
    door_precision_recall,
    f1_from_averages,
    mask_iou,
    score_grids,
    score_plan,
    score_plan_features,
)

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
