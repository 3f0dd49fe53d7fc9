"""The values of a plan's rows, computed outside any transaction.

Geometry in the room frame, in WGS84 and as text (:func:`plan_values`), the ``floor_plans`` row
(:func:`plan_row`), the door and furniture rows (:func:`feature_rows`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from shapely.geometry.base import BaseGeometry

from storage.geo import WGS84_DIGITS, to_geojson_text, to_wkt_text
from storage.repository._rows import jsonable_extra
from w2m_core.geo import Georeference
from w2m_core.types import Plan

__all__ = ["Geo", "area_m2", "feature_rows", "length_m", "mean_confidence", "plan_row", "plan_values"]


def mean_confidence(plan: Plan) -> float:
    """The plan's mean confidence: the mean over its footprint, door and furniture confidences."""
    confs = (plan.footprint_confidence, *plan.door_confidences, *plan.furniture_confidences)
    return float(np.mean(confs))


# ---------------------------------------------------------------------- frames and geometry
# The frame handling of save_plan: the first walk's frame (_anchored_to_room), the plan's geometry
# in the room frame (plan_values) and the other walks' frames (_walks_to_room).
@dataclasses.dataclass(frozen=True, slots=True)
class Geo:
    """Geometry of one feature, ready for its row: room frame, WGS84 (georeferenced rooms) and text."""

    local: BaseGeometry
    wgs84: BaseGeometry | None
    wkt: str
    geojson: str
    lonlat_geojson: str | None

    def columns(self, geom: str = "geom", text: str = "") -> dict[str, Any]:
        """Its row's columns: ``geom`` (room frame), ``{geom}_wgs84`` and ``{text}wkt`` ... (the texts)."""
        return {
            geom: self.local,
            f"{geom}_wgs84": self.wgs84,
            f"{text}wkt": self.wkt,
            f"{text}geojson": self.geojson,
            f"{text}lonlat_geojson": self.lonlat_geojson,
        }


def geo(g: BaseGeometry, georef: Georeference | None) -> Geo:
    """The row geometry of ``g`` (room-frame metres), in WGS84 too when the room is georeferenced.

    The texts are in RFC 7946 winding (:mod:`storage.geo`); the geometry columns keep ``g`` as it is.
    """
    w = georef.local_to_wgs84(g) if georef is not None else None
    return Geo(
        g,
        w,
        to_wkt_text(g),
        to_geojson_text(g),
        None if w is None else to_geojson_text(w, digits=WGS84_DIGITS),
    )


def length_m(g: BaseGeometry) -> float:
    return float(g.length)


def area_m2(g: BaseGeometry) -> float:
    return float(g.area)


def feature_rows(
    plan_id: int,
    kind: str,
    geos: list[Geo],
    confidences: Sequence[float],
    size_column: str,
    size: Callable[[BaseGeometry], float],
) -> list[dict[str, Any]]:
    """The rows of a plan's doors (``kind="door"``) or furniture pieces (``"furniture"``), in order.

    Each has its ``{kind}_index``, geometry columns (:meth:`Geo.columns`), ``size_column`` (its
    ``size``: a door's width in metres, a piece's area in square metres) and confidence.
    """
    return [
        {
            "plan_id": plan_id,
            f"{kind}_index": k,
            **g.columns(),
            size_column: size(g.local),
            "confidence": float(c),
        }
        for k, (g, c) in enumerate(zip(geos, confidences, strict=True))
    ]


def plan_values(plan: Plan, georef: Georeference | None) -> dict[str, Any]:
    """Everything of a plan's rows that needs no database (computed outside the transaction).

    ``plan`` is in the room frame (:func:`w2m_core.frames.plan_in_frame`); its grid transform is room
    to grid.
    """
    footprint: BaseGeometry = plan.footprint
    doors: list[BaseGeometry] = list(plan.doors)
    furniture: list[BaseGeometry] = list(plan.furniture.geoms)
    fp = geo(footprint, georef)
    bbox = fp.wgs84.bounds if fp.wgs84 is not None else (None, None, None, None)
    centroid = fp.wgs84.centroid if fp.wgs84 is not None else None
    return {
        "footprint": fp,
        "doors": [geo(d, georef) for d in doors],
        "furniture": [geo(p, georef) for p in furniture],
        "bbox": bbox,
        "centroid": None if centroid is None else (centroid.x, centroid.y),
        "room_to_grid": plan.transform,
        "area_m2": float(footprint.area),
        "furniture_area_m2": float(sum(p.area for p in furniture)),
        "mean_confidence": mean_confidence(plan),
        "extra": jsonable_extra(plan.extra),
    }


def plan_row(
    room_id: int, version: int, plan: Plan, ids: list[int], param_hash: str, h: str, p: dict[str, Any]
) -> dict[str, Any]:
    """The ``floor_plans`` row of a new version."""
    fp: Geo = p["footprint"]
    bbox = p["bbox"]
    centroid = p["centroid"] or (None, None)
    return {
        "room_id": room_id,
        "version": version,
        "model_version": plan.model_version,
        "param_hash": param_hash,
        "inputs_hash": h,
        "n_walks": len(ids),
        "has_erased_inputs": False,
        **fp.columns("footprint", text="footprint_"),
        "min_lon_deg": bbox[0],
        "min_lat_deg": bbox[1],
        "max_lon_deg": bbox[2],
        "max_lat_deg": bbox[3],
        "centroid_lon_deg": centroid[0],
        "centroid_lat_deg": centroid[1],
        "area_m2": p["area_m2"],
        "n_doors": len(plan.doors),
        "furniture_area_m2": p["furniture_area_m2"],
        "mean_confidence": p["mean_confidence"],
        "footprint_confidence": float(plan.footprint_confidence),
        "extra": p["extra"],
    }
