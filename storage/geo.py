"""Geometry text (WKT, GeoJSON) for the database and the analyst views.

Where a room lies on the earth, and its local metres in WGS84, is the core's
:class:`w2m_core.geo.Georeference`.
"""

from __future__ import annotations

import json

import shapely
from shapely.geometry.base import BaseGeometry

__all__ = ["to_geojson_text", "to_wkt_text"]


def to_wkt_text(geom: BaseGeometry, digits: int = 6) -> str:
    """WKT with ``digits`` decimals (metres: 1 µm; degrees: ~0.1 m)."""
    out: str = shapely.to_wkt(geom, rounding_precision=digits, trim=True)
    return out


def to_geojson_text(geom: BaseGeometry, digits: int = 6) -> str:
    """GeoJSON geometry text with ``digits`` decimals."""
    obj = json.loads(shapely.to_geojson(shapely.set_precision(geom, 10.0**-digits) if digits < 9 else geom))
    return json.dumps(obj, separators=(",", ":"))
