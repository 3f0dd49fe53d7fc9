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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pyproj import Geod

from w2m_core.errors import InvalidInputError
from w2m_core.grid import fit_rigid_transform
from w2m_core.types import RigidTransform

__all__ = ["GeoAnchor", "check_lonlat", "local_m_to_lonlat", "lonlat_to_local_m", "relative_transform"]

_GEOD = Geod(ellps="WGS84")


@dataclass(frozen=True, slots=True)
class GeoAnchor:
    """The WGS84 point at the origin of a walk's local frame (x east, y north, metres).

    Attributes
    ----------
    lon_deg, lat_deg : longitude in [-180, 180] and latitude in (-90, 90), degrees.
    """

    lon_deg: float
    lat_deg: float

    def __post_init__(self) -> None:
        if check_lonlat(np.array([self.lon_deg]), np.array([self.lat_deg])) is not None:
            raise InvalidInputError(
                f"anchor ({self.lon_deg}, {self.lat_deg}) is not a WGS84 (longitude, latitude) in degrees "
                "away from the poles"
            )


def check_lonlat(lon_deg: NDArray[np.float64], lat_deg: NDArray[np.float64]) -> int | None:
    """Index of the first (lon, lat) pair that is not a WGS84 position in degrees, or ``None``.

    Longitudes must lie in [-180, 180], latitudes in (-90, 90) (the local frames are undefined at the
    poles), both finite.
    """
    lon = np.asarray(lon_deg, dtype=np.float64)
    lat = np.asarray(lat_deg, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(lon) & np.isfinite(lat) & (np.abs(lon) <= 180.0) & (np.abs(lat) < 90.0))
    return int(np.argmax(bad)) if bad.any() else None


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
    az_deg, _, dist_m = _GEOD.inv(np.full(n, anchor.lon_deg), np.full(n, anchor.lat_deg), lon, lat)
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
    lon, lat, _ = _GEOD.fwd(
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
