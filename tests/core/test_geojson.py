"""GeoJSON geometry objects: rounding, winding, and the one-pass form agreeing with one at a time."""

from __future__ import annotations

import json

from shapely.geometry import LineString, MultiPolygon, Point, Polygon, mapping

from w2m_core.geojson import geojson_geometries, geojson_geometry


def test_a_clockwise_square_comes_out_counter_clockwise_and_rounded() -> None:
    square = Polygon([(0, 0), (0, 1.00049), (1, 1), (1, 0)])  # clockwise
    assert geojson_geometry(square) == {
        "type": "Polygon",
        "coordinates": [[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]],
    }


def test_a_hole_comes_out_clockwise() -> None:
    ring = [(0, 0), (4, 0), (4, 4), (0, 4)]
    hole = [(1, 1), (3, 1), (3, 3), (1, 3)]  # counter-clockwise
    got = geojson_geometry(Polygon(ring, [hole]))["coordinates"]
    assert got[1] == [[1.0, 1.0], [1.0, 3.0], [3.0, 3.0], [3.0, 1.0], [1.0, 1.0]]


def test_negative_zero_is_written_as_zero() -> None:
    got = geojson_geometry(LineString([(-0.0001, 2.0), (1.0, -0.0002)]))
    assert got == {"type": "LineString", "coordinates": [[0.0, 2.0], [1.0, 0.0]]}
    assert "-0.0" not in json.dumps(got)


def test_one_pass_over_many_equals_each_alone_and_the_mapping_round_trip() -> None:
    geoms = [
        Polygon([(0.12345, 0), (2, 0.5), (1, 3.33333)]),
        LineString([(0.5, 0.25), (7.0004, 1)]),
        MultiPolygon([Polygon([(0, 0), (1, 0), (1, 1)]), Polygon([(5, 5), (6, 5), (6, 6)])]),
        Point(1.23456, 7.0),
    ]
    together = geojson_geometries(geoms)
    assert together == [geojson_geometry(g) for g in geoms]
    # the direct forms of polygons and lines are what the JSON round trip of shapely's mapping gives
    assert together[1] == json.loads(json.dumps(mapping(LineString([(0.5, 0.25), (7.0, 1)]))))
    assert together[2]["type"] == "MultiPolygon" and len(together[2]["coordinates"]) == 2
    assert together[3] == {"type": "Point", "coordinates": [1.235, 7.0]}
    assert geojson_geometries([]) == []
