"""GeoJSON geometry objects of shapely geometries: coordinates rounded, RFC 7946 winding.

Used for plan files (:mod:`w2m_core.planfile`), stored texts and exports; local coordinates are
rounded to 1 mm (``DIGITS``), longitudes and latitudes to 1e-7 degrees (``WGS84_DIGITS``, about 1 cm).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Polygon, mapping
from shapely.geometry.base import BaseGeometry

__all__ = ["DIGITS", "WGS84_DIGITS", "geojson_geometries", "geojson_geometry", "round_xy"]

DIGITS = 3
"""Decimal digits of local coordinates in metres (1 mm)."""
WGS84_DIGITS = 7
"""Decimal digits of WGS84 longitudes and latitudes."""


def round_xy(xy: NDArray[np.float64], digits: int = DIGITS) -> NDArray[np.float64]:
    """``xy[:, :2]`` rounded to ``digits`` decimals, -0.0 as 0.0 (``+ 0.0`` does that)."""
    out: NDArray[np.float64] = np.round(np.asarray(xy, dtype=np.float64)[:, :2], digits) + 0.0
    return out


def geojson_geometry(geom: BaseGeometry, digits: int = DIGITS) -> dict[str, Any]:
    """A GeoJSON geometry object of ``geom``: coordinates rounded to ``digits``, RFC 7946 winding.

    Polygon exteriors come out counter-clockwise and holes clockwise, whatever the input's order.

    >>> geojson_geometry(Polygon([(0, 0), (0, 1), (1, 1)]), digits=1)["coordinates"]
    [[[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]]
    """
    return geojson_geometries([geom], digits)[0]


def geojson_geometries(geoms: Sequence[BaseGeometry], digits: int = DIGITS) -> list[dict[str, Any]]:
    """:func:`geojson_geometry` of each of ``geoms``, rounded and oriented in one pass over them all."""
    if not geoms:
        return []
    arr = np.asarray(list(geoms), dtype=object)
    done = shapely.orient_polygons(shapely.transform(arr, lambda xy: round_xy(xy, digits)))
    return [_geojson_of(g) for g in done]


def _geojson_of(g: BaseGeometry) -> dict[str, Any]:
    if isinstance(g, Polygon):  # the common kinds directly, as the round trip below gives them
        rings = [g.exterior, *g.interiors] if not g.is_empty else []
        return {"type": "Polygon", "coordinates": [_ring_list(r) for r in rings]}
    if isinstance(g, LineString):
        return {"type": "LineString", "coordinates": _ring_list(g)}
    out: dict[str, Any] = json.loads(json.dumps(mapping(g)))
    return out


def _ring_list(line: BaseGeometry) -> list[list[float]]:
    out: list[list[float]] = shapely.get_coordinates(line).tolist()
    return out
