"""Where a walk's frame lies on the earth: a WGS84 anchor at its origin."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError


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
