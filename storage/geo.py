"""Geometry text (WKT, GeoJSON) for the database and the analyst views.

Where a room lies on the earth, and its local metres in WGS84, is the core's
:class:`w2m_core.geo.Georeference`. Every text follows the winding of the plan files (RFC 7946:
polygon exteriors counter-clockwise, holes clockwise), whatever the order of the geometry's rings.
"""

from __future__ import annotations

import json

import shapely
from shapely.geometry.base import BaseGeometry

from w2m_core.planfile import WGS84_DIGITS, geojson_geometry

__all__ = ["LOCAL_DIGITS", "WGS84_DIGITS", "to_geojson_text", "to_wkt_text"]

LOCAL_DIGITS = 6
"""Decimals of local metres in the stored texts (1 µm)."""


def to_wkt_text(geom: BaseGeometry, digits: int = LOCAL_DIGITS) -> str:
    """WKT with ``digits`` decimals (metres: 1 µm; degrees: ~0.1 m), exteriors counter-clockwise.

    >>> to_wkt_text(shapely.Polygon([(0, 0), (0, 1), (1, 1)]))
    'POLYGON ((0 0, 1 1, 0 1, 0 0))'
    """
    out: str = shapely.to_wkt(shapely.orient_polygons(geom), rounding_precision=digits, trim=True)
    return out


def to_geojson_text(geom: BaseGeometry, digits: int = LOCAL_DIGITS) -> str:
    """Compact GeoJSON geometry text with ``digits`` decimals, in RFC 7946 winding.

    >>> to_geojson_text(shapely.Polygon([(0, 0), (0, 1), (1, 1)]))
    '{"type":"Polygon","coordinates":[[[0.0,0.0],[1.0,1.0],[0.0,1.0],[0.0,0.0]]]}'
    """
    return json.dumps(geojson_geometry(geom, digits), separators=(",", ":"))
