"""Room-local metres to WGS84; the geometry texts of the database."""

from __future__ import annotations

import json

import pytest
import shapely
from pyproj import Transformer
from shapely.geometry import MultiPolygon, Point, Polygon

from storage.geo import WGS84_DIGITS, to_geojson_text, to_wkt_text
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


def test_geometry_texts_follow_rfc7946_winding() -> None:
    """The view texts wind as the plan files do: exteriors counter-clockwise, holes clockwise."""
    clockwise = Polygon([(0, 0), (0, 3), (4, 3), (4, 0)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    assert not clockwise.exterior.is_ccw
    for g in (shapely.from_geojson(to_geojson_text(clockwise)), shapely.from_wkt(to_wkt_text(clockwise))):
        assert g.exterior.is_ccw and not g.interiors[0].is_ccw and g.equals(clockwise)
    multi = shapely.from_geojson(to_geojson_text(MultiPolygon([clockwise, clockwise.buffer(0)])))
    assert all(p.exterior.is_ccw for p in multi.geoms)


def test_wgs84_text_has_7_decimals() -> None:
    g = Georeference(8.5417, 47.3769).local_to_wgs84(Polygon([(0, 0), (3.3, 0), (3.3, 2.2)]))
    coords = json.loads(to_geojson_text(g, digits=WGS84_DIGITS))["coordinates"][0]
    assert all(round(c, 7) == c for xy in coords for c in xy)
    assert any(round(c, 6) != c for xy in coords for c in xy)  # not coarser either
