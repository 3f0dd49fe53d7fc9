"""Room-local metres to WGS84."""

from __future__ import annotations

import pytest
from pyproj import Transformer
from shapely.geometry import Point

from w2m_core.geo import Georeference


def test_local_to_wgs84_matches_the_azimuthal_equidistant_projection() -> None:
    g = Georeference(8.5417, 47.3769, heading_deg=0.0)
    tr = Transformer.from_crs(
        "+proj=aeqd +lat_0=47.3769 +lon_0=8.5417 +datum=WGS84 +units=m", "EPSG:4326", always_xy=True
    )
    for x, y in [(0.0, 100.0), (50.0, -20.0), (3.0, 4.0)]:
        p = g.local_to_wgs84(Point(x, y))
        lon, lat = tr.transform(x, y)
        assert (p.x, p.y) == pytest.approx((lon, lat), abs=1e-9)


def test_heading_turns_the_room_frame() -> None:
    # heading 90: the room's +y axis points east, its +x axis south
    g = Georeference(8.5417, 47.3769, heading_deg=90.0)
    east = g.local_to_wgs84(Point(0.0, 100.0))
    assert east.x > 8.5417 + 0.001 and east.y == pytest.approx(47.3769, abs=1e-6)
    south = g.local_to_wgs84(Point(100.0, 0.0))
    assert south.y < 47.3769 - 0.0008 and south.x == pytest.approx(8.5417, abs=1e-6)
    assert g.local_to_wgs84(Point(0.0, 0.0)).equals_exact(Point(8.5417, 47.3769), 1e-12)
