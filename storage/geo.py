"""Room-local metres to WGS84 and geometry text (WKT, GeoJSON) for the analyst views.

A georeferenced room has an anchor (lon, lat, degrees, WGS84) at the origin of its local frame and a
heading: the compass bearing, degrees clockwise from true north, of the local +y axis. Local
metres map to east/north metres of an azimuthal equidistant projection centred on the anchor, then to
lon/lat with pyproj.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from pyproj import Geod
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError
from w2m_core.geo import GeoAnchor, relative_transform
from w2m_core.types import RigidTransform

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
        """``geom`` (room-local metres) in WGS84 lon/lat degrees.

        Local points become east/north offsets (rotated by the heading), which are walked along the
        WGS84 ellipsoid from the anchor: the azimuthal equidistant projection centred on the anchor.
        """
        b = math.radians(self.heading_deg)
        c, s = math.cos(b), math.sin(b)

        def to_lonlat(xy: NDArray[np.float64]) -> NDArray[np.float64]:
            east = xy[:, 0] * c + xy[:, 1] * s
            north = -xy[:, 0] * s + xy[:, 1] * c
            az_deg = np.degrees(np.arctan2(east, north))
            dist_m = np.hypot(east, north)
            n = xy.shape[0]
            lon, lat, _ = _GEOD.fwd(
                np.full(n, self.anchor_lon_deg), np.full(n, self.anchor_lat_deg), az_deg, dist_m
            )
            return np.column_stack([lon, lat])

        out: BaseGeometry = shapely.transform(geom, to_lonlat)
        return out

    def frame_of(self, anchor: GeoAnchor) -> RigidTransform:
        """The transform from a walk frame anchored at ``anchor`` (x east, y north) to the room frame.

        A georeferenced walk (a lon/lat trajectory, :mod:`w2m_core.geo`) lies in metres east and north
        of its anchor; the room frame is east/north of the room's anchor turned by its heading.
        """
        east_north = relative_transform(anchor, GeoAnchor(self.anchor_lon_deg, self.anchor_lat_deg))
        return RigidTransform(math.radians(self.heading_deg), (0.0, 0.0), (0.0, 0.0)).compose(east_north)


_GEOD = Geod(ellps="WGS84")


def to_wkt_text(geom: BaseGeometry, digits: int = 6) -> str:
    """WKT with ``digits`` decimals (metres: 1 µm; degrees: ~0.1 m)."""
    out: str = shapely.to_wkt(geom, rounding_precision=digits, trim=True)
    return out


def to_geojson_text(geom: BaseGeometry, digits: int = 6) -> str:
    """GeoJSON geometry text with ``digits`` decimals."""
    obj = json.loads(shapely.to_geojson(shapely.set_precision(geom, 10.0**-digits) if digits < 9 else geom))
    return json.dumps(obj, separators=(",", ":"))
