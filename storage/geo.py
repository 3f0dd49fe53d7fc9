"""Room-local metres to WGS84 and geometry text (WKT, GeoJSON) for the analyst views.

A georeferenced room has an anchor (lon, lat, degrees, WGS84) at the origin of its local frame and a
heading: the compass bearing, degrees clockwise from true north, of the local +y axis. Local
metres map to east/north metres of an azimuthal equidistant projection centred on the anchor, then to
lon/lat with pyproj.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.affinity
from numpy.typing import NDArray
from pyproj import Transformer
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError

__all__ = ["Georeference", "to_geojson_text", "to_wkt_text"]


@dataclass(frozen=True, slots=True)
class Georeference:
    """Where a room's local frame lies on the earth.

    Attributes
    ----------
    anchor_lon_deg, anchor_lat_deg : WGS84 position of the local origin, degrees.
    heading_deg : bearing of the local +y axis, degrees clockwise from true north.
    """

    anchor_lon_deg: float
    anchor_lat_deg: float
    heading_deg: float = 0.0

    def __post_init__(self) -> None:
        if not (-180.0 <= self.anchor_lon_deg <= 180.0 and -90.0 < self.anchor_lat_deg < 90.0):
            raise InvalidInputError(
                f"anchor ({self.anchor_lon_deg}, {self.anchor_lat_deg}) is not a WGS84 lon/lat in degrees"
            )
        if not math.isfinite(self.heading_deg):
            raise InvalidInputError(f"heading_deg={self.heading_deg} must be finite")

    def local_to_wgs84(self, geom: BaseGeometry) -> BaseGeometry:
        """``geom`` (room-local metres) in WGS84 lon/lat degrees."""
        b = math.radians(self.heading_deg)
        c, s = math.cos(b), math.sin(b)
        # east = x cos b + y sin b, north = -x sin b + y cos b
        en = shapely.affinity.affine_transform(geom, (c, s, -s, c, 0.0, 0.0))
        tr = _transformer(self.anchor_lon_deg, self.anchor_lat_deg)
        out: BaseGeometry = shapely.transform(en, lambda xy: _project(tr, xy))
        return out


def _project(tr: Transformer, xy: NDArray[np.float64]) -> NDArray[np.float64]:
    lon, lat = tr.transform(xy[:, 0], xy[:, 1])
    return np.column_stack([lon, lat])


@functools.lru_cache(maxsize=4096)
def _transformer(lon_deg: float, lat_deg: float) -> Transformer:
    proj = f"+proj=aeqd +lat_0={lat_deg!r} +lon_0={lon_deg!r} +datum=WGS84 +units=m +no_defs"
    return Transformer.from_crs(proj, "EPSG:4326", always_xy=True)


def to_wkt_text(geom: BaseGeometry, digits: int = 6) -> str:
    """WKT with ``digits`` decimals (metres: 1 µm; degrees: ~0.1 m)."""
    out: str = shapely.to_wkt(geom, rounding_precision=digits, trim=True)
    return out


def to_geojson_text(geom: BaseGeometry, digits: int = 6) -> str:
    """GeoJSON geometry text with ``digits`` decimals."""
    obj = json.loads(shapely.to_geojson(shapely.set_precision(geom, 10.0**-digits) if digits < 9 else geom))
    return json.dumps(obj, separators=(",", ":"))
