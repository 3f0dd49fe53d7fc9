"""What changed between two versions of a room's plan: numbers, footprint overlap, doors matched.

Both versions are in the room's frame (the repository stores every version there), so their
geometry compares directly, in metres.
"""

from __future__ import annotations

from typing import Any

from shapely.geometry import LineString, Point

from flows.viewer.documents import walk_fused_flags
from storage.records import StoredPlan

__all__ = ["DOOR_MATCH_M", "plan_diff", "plan_numbers"]

DOOR_MATCH_M = 0.5
"""Two doors of two versions are the same door when their midpoints lie within this (metres)."""

_NUMBERS = (
    "area_m2",
    "n_doors",
    "n_furniture",
    "furniture_area_m2",
    "footprint_confidence",
    "mean_confidence",
    "n_walks",
    "n_walks_fused",
)
"""The numbers of a version that :func:`plan_diff` subtracts, in the order it lists them."""


def plan_numbers(stored: StoredPlan) -> dict[str, Any]:
    """A version's numbers: areas (m²), counts, confidences, walks, model and date."""
    s, plan = stored.summary, stored.plan
    return {
        "version": s.version,
        "created_at": s.created_at.isoformat(),
        "model_version": s.model_version,
        "area_m2": round(s.area_m2, 3),
        "n_doors": len(plan.doors),
        "n_furniture": len(plan.furniture.geoms),
        "furniture_area_m2": round(s.furniture_area_m2, 3),
        "footprint_confidence": round(plan.footprint_confidence, 4),
        "mean_confidence": round(s.mean_confidence, 4),
        "n_walks": s.n_walks,
        "n_walks_fused": sum(walk_fused_flags(stored)),
    }


def _midpoint(door: LineString) -> Point:
    return door.interpolate(0.5, normalized=True)


def _match_doors(a: StoredPlan, b: StoredPlan, tol_m: float) -> dict[str, Any]:
    """Doors of ``b`` matched to those of ``a`` (nearest midpoints first, within ``tol_m``)."""
    da, db = a.plan.doors, b.plan.doors
    pairs = sorted(
        (_midpoint(x).distance(_midpoint(y)), i, j) for i, x in enumerate(da) for j, y in enumerate(db)
    )
    used_a: set[int] = set()
    used_b: set[int] = set()
    matched = []
    for d, i, j in pairs:
        if d > tol_m or i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        matched.append(
            {
                "a": i,
                "b": j,
                "moved_m": round(d, 3),
                "width_change_m": round(db[j].length - da[i].length, 3),
                "confidence_change": round(b.plan.door_confidences[j] - a.plan.door_confidences[i], 4) + 0.0,
            }
        )
    return {
        "matched": sorted(matched, key=lambda m: m["a"]),
        "added": [j for j in range(len(db)) if j not in used_b],
        "removed": [i for i in range(len(da)) if i not in used_a],
    }


def plan_diff(a: StoredPlan, b: StoredPlan, door_match_m: float = DOOR_MATCH_M) -> dict[str, Any]:
    """The difference of version ``b`` from version ``a`` of one room.

    Returns
    -------
    dict
        ``a``, ``b``: :func:`plan_numbers` of each; ``change``: ``b - a`` of each number;
        ``footprint``: ``iou`` (intersection over union of the footprints), ``added_m2`` (in ``b``
        only), ``removed_m2`` (in ``a`` only), ``centroid_shift_m``; ``doors``: ``matched`` pairs of
        door indices (``a``, ``b``, how far the door moved, its change of width and confidence),
        ``added`` (indices in ``b``) and ``removed`` (indices in ``a``).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> round(box(0, 0, 5, 4).intersection(box(0, 0, 6, 4)).area / box(0, 0, 6, 4).area, 4)
    0.8333
    """
    na, nb = plan_numbers(a), plan_numbers(b)
    fa, fb = a.plan.footprint, b.plan.footprint
    union = fa.union(fb).area
    return {
        "room_key": b.summary.room_key,
        "a": na,
        "b": nb,
        "change": {k: round(nb[k] - na[k], 4) + 0 for k in _NUMBERS},
        "footprint": {
            "iou": round(fa.intersection(fb).area / union, 4) if union > 0 else 1.0,
            "added_m2": round(fb.difference(fa).area, 3),
            "removed_m2": round(fa.difference(fb).area, 3),
            "centroid_shift_m": round(fa.centroid.distance(fb.centroid), 3),
        },
        "doors": _match_doors(a, b, door_match_m),
    }
