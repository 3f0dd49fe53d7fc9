"""Georeferenced walk files: ``lon_deg, lat_deg`` columns read into metres of a local walk frame.

The frame has its origin at the first sample, x east and y north (:func:`w2m_core.geo.lonlat_to_local_m`);
its :class:`~w2m_core.geo.GeoAnchor` says where that origin lies, so that several walks of a room can
be put in one frame before they are fused.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import RecordingError
from w2m_core.geo import GeoAnchor, check_lonlat, lonlat_to_local_m


def _lonlat_to_walk_frame(
    path: Path, x: NDArray[np.float64], y: NDArray[np.float64], where: Callable[[int], str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], GeoAnchor]:
    """Longitudes ``x`` and latitudes ``y`` (n,) in WGS84 degrees to metres east and north, and the anchor.

    Raises
    ------
    RecordingError
        A position is not a longitude in [-180, 180] and a latitude in (-90, 90).
    """
    k_bad = check_lonlat(x, y)
    if k_bad is not None:
        raise RecordingError(
            f"{path}{where(k_bad)}: (lon_deg, lat_deg) = ({x[k_bad]}, {y[k_bad]}) is not a WGS84 "
            "longitude in [-180, 180] and latitude in (-90, 90); are the columns swapped, or in radians?"
        )
    anchor = GeoAnchor(float(x[0]), float(y[0]))
    x, y = lonlat_to_local_m(anchor, x, y).T
    return x, y, anchor
