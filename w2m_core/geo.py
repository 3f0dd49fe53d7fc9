"""Walks on the earth: WGS84 lon/lat to local metres and back, around an anchor.

A georeferenced walk (a trajectory file with ``lon_deg, lat_deg`` columns, see
:mod:`w2m_core.recordings`) is kept in local metres: x east and y north of its :class:`GeoAnchor`, the
WGS84 point at the frame's origin. Local metres are the azimuthal equidistant projection centred on the
anchor (distance and azimuth along the WGS84 ellipsoid, :class:`pyproj.Geod`), the projection
``storage.geo`` uses to put room-local plans on the map, so a walk read from lon/lat and a room anchored
at the same point share one frame. At room scale (tens of metres) the projection is a rigid map to within
micrometres, so two anchored walks can be put in one frame (:func:`relative_transform`) before they are
fused (:func:`w2m_core.fusion.fuse_walks`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from w2m_core.errors import InvalidInputError
from w2m_core.grid import fit_rigid_transform
from w2m_core.types import GeoAnchor, RigidTransform, check_lonlat

if TYPE_CHECKING:
    from pyproj import Geod

__all__ = [
    "GeoAnchor",
    "Georeference",
    "check_lonlat",
    "local_m_to_lonlat",
    "lonlat_to_local_m",
    "relative_transform",
]


@functools.lru_cache(maxsize=1)
def _geod() -> Geod:
    """The WGS84 ellipsoid (pyproj imported on first use: reading a metre walk needs none of it)."""
    from pyproj import Geod

    return Geod(ellps="WGS84")


def lonlat_to_local_m(
    anchor: GeoAnchor, lon_deg: NDArray[np.float64], lat_deg: NDArray[np.float64]
) -> NDArray[np.float64]:
    """WGS84 positions in the anchor's local frame.

    Parameters
    ----------
    anchor : the origin of the frame.
    lon_deg, lat_deg : (n,) degrees.

    Returns
    -------
    (n, 2) float64 metres, x east and y north of the anchor (azimuthal equidistant).

    Raises
    ------
    InvalidInputError
        Shapes differ or a position is not lon/lat degrees (:func:`check_lonlat`).

    Examples
    --------
    >>> a = GeoAnchor(8.5417, 47.3769)
    >>> xy = lonlat_to_local_m(a, np.array([8.5417, 8.5417]), np.array([47.3769, 47.3779]))
    >>> (np.round(xy, 2) + 0.0).tolist()  # 0.001 degrees of latitude: about 111 m north
    [[0.0, 0.0], [0.0, 111.18]]
    """
    lon = np.atleast_1d(np.asarray(lon_deg, dtype=np.float64))
    lat = np.atleast_1d(np.asarray(lat_deg, dtype=np.float64))
    if lon.shape != lat.shape or lon.ndim != 1:
        raise InvalidInputError(f"lon_deg {lon.shape} and lat_deg {lat.shape} must be (n,) arrays of one n")
    k = check_lonlat(lon, lat)
    if k is not None:
        raise InvalidInputError(f"position {k} ({lon[k]}, {lat[k]}) is not a WGS84 (longitude, latitude)")
    n = lon.shape[0]
    az_deg, _, dist_m = _geod().inv(np.full(n, anchor.lon_deg), np.full(n, anchor.lat_deg), lon, lat)
    az = np.radians(np.asarray(az_deg, dtype=np.float64))
    d = np.asarray(dist_m, dtype=np.float64)
    return np.column_stack([d * np.sin(az), d * np.cos(az)])


def local_m_to_lonlat(anchor: GeoAnchor, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Local metres (x east, y north of ``anchor``) to WGS84, the inverse of :func:`lonlat_to_local_m`.

    Parameters
    ----------
    anchor : the origin of the frame.
    xy_m : (n, 2) metres.

    Returns
    -------
    (n, 2) float64 (longitude, latitude) degrees.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InvalidInputError(f"xy_m has shape {xy.shape}, expected (n, 2)")
    n = xy.shape[0]
    az_deg = np.degrees(np.arctan2(xy[:, 0], xy[:, 1]))
    lon, lat, _ = _geod().fwd(
        np.full(n, anchor.lon_deg), np.full(n, anchor.lat_deg), az_deg, np.hypot(xy[:, 0], xy[:, 1])
    )
    return np.column_stack([np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64)])


def relative_transform(source: GeoAnchor, target: GeoAnchor, span_m: float = 50.0) -> RigidTransform:
    """The rigid transform from one anchored frame to another (both x east, y north).

    Points of ``source``'s frame within ``span_m`` of its origin are sent through WGS84 into
    ``target``'s frame and a rotation and translation are fitted to them (the frames differ by the
    meridian convergence between the anchors, a rotation of about ``1e-5`` rad per 100 m apart, and
    the projections' distortion, micrometres at room scale).

    Returns
    -------
    :class:`~w2m_core.types.RigidTransform` mapping ``source``-frame metres to ``target``-frame metres.

    Examples
    --------
    >>> a, b = GeoAnchor(8.5417, 47.3769), GeoAnchor(8.5418, 47.3769)
    >>> t = relative_transform(b, a)  # b lies about 7.5 m east of a
    >>> (np.round(t.apply(np.array([[0.0, 0.0]])), 3) + 0.0).tolist()
    [[7.552, 0.0]]
    """
    s = float(span_m)
    src = np.array([[0.0, 0.0], [s, 0.0], [0.0, s], [-s, 0.0], [0.0, -s], [s, s]])
    dst = lonlat_to_local_m(target, *local_m_to_lonlat(source, src).T)
    return fit_rigid_transform(src, dst)


@dataclass(frozen=True, slots=True)
class Georeference:
    """Where a room's local frame lies on the earth.

    The room frame is the local east/north frame of its anchor (:func:`local_m_to_lonlat`, the
    azimuthal equidistant projection on the WGS84 ellipsoid) turned by its heading.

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
        anchor = GeoAnchor(self.anchor_lon_deg, self.anchor_lat_deg)

        def to_lonlat(xy: NDArray[np.float64]) -> NDArray[np.float64]:
            east = xy[:, 0] * c + xy[:, 1] * s
            north = -xy[:, 0] * s + xy[:, 1] * c
            return local_m_to_lonlat(anchor, np.column_stack([east, north]))

        out: BaseGeometry = shapely.transform(geom, to_lonlat)
        return out

    def frame_of(self, anchor: GeoAnchor) -> RigidTransform:
        """The transform from a walk frame anchored at ``anchor`` (x east, y north) to the room frame.

        A georeferenced walk (a lon/lat trajectory, :mod:`w2m_core.geo`) lies in metres east and north
        of its anchor; the room frame is east/north of the room's anchor turned by its heading.
        """
        east_north = relative_transform(anchor, GeoAnchor(self.anchor_lon_deg, self.anchor_lat_deg))
        return RigidTransform(math.radians(self.heading_deg), (0.0, 0.0), (0.0, 0.0)).compose(east_north)
