"""Result containers of the paper's evaluation: per-room scores and the per-method table (Sec. 7.1).

:class:`RoomScores` holds the seven values of one room (precision and recall of interior, doors and
furniture, and the footprint IoU), each in [0, 1] or ``nan`` when undefined (see
:mod:`w2m_core.metrics`); :class:`ScoreTable` is the paper's Table 2 for one method, one
:class:`ElementScores` row per element. All three convert to JSON-safe dicts (``nan`` as ``None``)
and the table to Markdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from w2m_core.errors import InvalidInputError

__all__ = ["ELEMENTS", "ElementScores", "RoomScores", "ScoreTable"]

ELEMENTS = ("interior", "doors", "furniture")


@dataclass(frozen=True, slots=True)
class RoomScores:
    """Scores of one predicted room against its ground truth.

    Every value is in [0, 1], or ``nan`` when undefined (see :mod:`w2m_core.metrics`): a precision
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
        return {f.name: json_float(getattr(self, f.name)) for f in fields(self)}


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
            "precision": json_float(self.precision),
            "recall": json_float(self.recall),
            "f1": json_float(self.f1),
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
                f"| {r.element.capitalize()} | {fmt_score(r.precision)} | {fmt_score(r.recall)} | {fmt_score(r.f1)} "
                f"| {r.n_rooms_precision} / {r.n_rooms_recall} |"
            )
        lines.append(f"| Footprint IoU | {fmt_score(self.footprint_iou)} | | | {self.n_rooms_iou} |")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """Plain nested values (JSON-safe, ``nan`` as ``None``)."""
        return {
            "method": self.method,
            "n_rooms": self.n_rooms,
            "rows": [r.to_dict() for r in self.rows],
            "footprint_iou": json_float(self.footprint_iou),
            "n_rooms_iou": self.n_rooms_iou,
        }


def fmt_score(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.3f}"


def json_float(x: float) -> float | None:
    return None if math.isnan(x) else float(x)
