"""Analyst views and queries on both backends; the read-only role on PostgreSQL."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import shapely
from sqlalchemy import Engine, text
from sqlalchemy.exc import ProgrammingError

from storage.analyst_queries import QUERIES
from storage.repository import Repository
from tests.storage.helpers import box_plan, ingest_walk, is_postgres
from w2m_core.geo import Georeference


@pytest.fixture
def city(repo: Repository) -> Repository:
    """big: 6x5 m, 2 doors, next to the point, walked by two contributors; small: 4x3 m, 1 door,
    120 m east; far: 30 km away, no furniture; worse: two versions, confidence falling; local: not
    georeferenced, in no building. Buildings: zurich/HB (big, small), zurich/ETH (worse), bern/HB (far)."""
    repo.ensure_room("big", Georeference(8.5417, 47.3769), site="zurich", building="HB")
    repo.ensure_room("small", Georeference(8.5433, 47.3769), site="zurich", building="HB")
    repo.ensure_room("far", Georeference(8.9, 47.5), site="bern", building="HB")
    repo.ensure_room("worse", Georeference(8.5417, 47.3771), site="zurich", building="ETH")
    repo.ensure_room("local")
    two = [ingest_walk(repo, "big"), ingest_walk(repo, "big", contributor="device-B", salt="2")]
    repo.save_plan("big", box_plan(6, 5, n_doors=2, confidence=0.9, n_walks=2), walk_ids=two, param_hash="p")
    repo.save_plan(
        "small",
        box_plan(4, 3, n_doors=1, confidence=0.4),
        walk_ids=[ingest_walk(repo, "small")],
        param_hash="p",
    )
    repo.save_plan(
        "far", box_plan(8, 4, n_doors=3, furniture=False), walk_ids=[ingest_walk(repo, "far")], param_hash="p"
    )
    w = ingest_walk(repo, "worse")
    repo.save_plan("worse", box_plan(5, 5, n_doors=2, confidence=0.9), walk_ids=[w], param_hash="p")
    repo.save_plan(
        "worse", box_plan(5, 5, n_doors=2, confidence=0.6, model_version="m2"), walk_ids=[w], param_hash="p"
    )
    repo.save_plan("local", box_plan(7, 4, n_doors=2), walk_ids=[ingest_walk(repo, "local")], param_hash="p")
    return repo


def _rows(engine: Engine, sql: str) -> list[tuple[object, ...]]:
    with engine.connect() as c:
        return [tuple(r) for r in c.execute(text(sql))]


PER_BUILDING = [
    ("bern", "HB", 1, 1, 32.0, 0.0, 0.0),
    ("zurich", "ETH", 1, 0, 25.0, 1.0, 4.0),
    ("zurich", "HB", 2, 2, 42.0, 2.0, 4.8),  # 2 m² of 42 m²
]
"""The known answer of the per-building query on ``city``."""


def _per_building(rows: list[tuple[object, ...]]) -> list[tuple[object, ...]]:
    return [
        (r[0], r[1], int(str(r[2])), int(str(r[3])), *(round(float(str(v)), 4) for v in r[4:])) for r in rows
    ]


def test_views_carry_site_building_first_version_and_contributors(city: Repository, engine: Engine) -> None:
    added = "site, building, is_first_version, n_contributors"
    plans = _rows(engine, f"SELECT room_key, version, {added} FROM current_floor_plans ORDER BY room_key")
    assert [(r[0], r[1], r[2], r[3], bool(r[4]), r[5]) for r in plans] == [
        ("big", 1, "zurich", "HB", True, 2),
        ("far", 1, "bern", "HB", True, 1),
        ("local", 1, None, None, True, 1),
        ("small", 1, "zurich", "HB", True, 1),
        ("worse", 2, "zurich", "ETH", False, 1),
    ]
    hist = _rows(
        engine,
        f"SELECT version, {added} FROM floor_plan_history WHERE room_key = 'worse' ORDER BY version",
    )
    assert [(r[0], r[1], r[2], bool(r[3]), r[4]) for r in hist] == [
        (1, "zurich", "ETH", True, 1),
        (2, "zurich", "ETH", False, 1),
    ]
    for view, n in (("current_doors", 10), ("current_furniture", 4)):
        rows = _rows(engine, f"SELECT room_key, {added} FROM {view} ORDER BY room_key")
        assert len(rows) == n
        by_room = {r[0]: (r[1], r[2], bool(r[3]), r[4]) for r in rows}
        assert by_room["big"] == ("zurich", "HB", True, 2)
        assert by_room["worse"] == ("zurich", "ETH", False, 1)
        assert by_room["local"] == (None, None, True, 1)


def test_view_geojson_follows_rfc7946_winding(city: Repository, engine: Engine) -> None:
    """Exterior rings counter-clockwise in every geometry text, local and WGS84, with 7 decimals."""
    texts = _rows(
        engine, "SELECT footprint_geojson, footprint_lonlat_geojson, footprint_wkt FROM current_floor_plans"
    )
    texts += _rows(engine, "SELECT geojson, lonlat_geojson, wkt FROM current_furniture")
    assert len(texts) == 9
    for gj, lonlat, wkt in texts:
        for g in [shapely.from_geojson(str(gj)), shapely.from_wkt(str(wkt))] + (
            [] if lonlat is None else [shapely.from_geojson(str(lonlat))]
        ):
            assert g.geom_type == "Polygon" and g.exterior.is_ccw
        if lonlat is not None:
            coords = json.loads(str(lonlat))["coordinates"][0]
            assert all(round(c, 7) == c for xy in coords for c in xy)


def test_views_show_current_versions_with_plain_columns(city: Repository, engine: Engine) -> None:
    rows = _rows(
        engine,
        "SELECT room_key, version, area_m2, n_doors, furniture_area_m2 FROM current_floor_plans ORDER BY room_key",
    )
    assert [(r[0], r[1]) for r in rows] == [("big", 1), ("far", 1), ("local", 1), ("small", 1), ("worse", 2)]
    assert rows[0][2] == pytest.approx(30.0) and rows[0][3] == 2 and rows[0][4] == pytest.approx(1.0)
    (wkt, gj, lonlat) = _rows(
        engine,
        "SELECT footprint_wkt, footprint_geojson, footprint_lonlat_geojson FROM current_floor_plans WHERE room_key = 'big'",
    )[0]
    assert str(wkt).startswith("POLYGON") and '"Polygon"' in str(gj) and "47.37" in str(lonlat)
    hist = _rows(
        engine, "SELECT version, is_current FROM floor_plan_history WHERE room_key = 'worse' ORDER BY version"
    )
    assert [(v, bool(c)) for v, c in hist] == [(1, False), (2, True)]
    doors = _rows(
        engine,
        "SELECT room_key, door_index, width_m FROM current_doors WHERE room_key = 'worse' ORDER BY door_index",
    )
    assert [d[1] for d in doors] == [0, 1] and doors[0][2] == pytest.approx(0.9)
    furn = _rows(engine, "SELECT room_key, area_m2 FROM current_furniture ORDER BY room_key")
    assert [f[0] for f in furn] == ["big", "local", "small", "worse"]


@pytest.mark.parametrize("k", range(len(QUERIES)))
def test_readme_queries(city: Repository, engine: Engine, k: int) -> None:
    q = QUERIES[k]
    rows = _rows(engine, q.portable)
    keys = [r[0] for r in rows]
    if k == 0:
        assert keys == ["far", "big", "local", "worse"]  # 32, 30, 28, 25 m²
    elif k == 1:
        assert keys == ["worse"] and rows[0][2] == pytest.approx(0.6) and rows[0][3] == pytest.approx(0.9)
    elif k == 2:
        assert keys == ["big", "worse", "small"]
        assert rows[2][3] == pytest.approx(120.0 + 1.5, abs=3.0)  # centroid 2 m east of the anchor
    elif k == 3:
        assert keys[0] == "small" and float(rows[0][3]) == pytest.approx(100 / 12, abs=0.05)
    elif k == 4:
        assert keys == ["small"] and len(rows) == 1 and '"LineString"' in str(rows[0][4])
    else:
        assert _per_building(rows) == PER_BUILDING
    if q.postgis and is_postgres(str(engine.url)):
        pg = _rows(engine, q.postgis)
        assert [r[0] for r in pg] == ["big", "worse", "small"]
        assert pg[0][3] == pytest.approx(0.0, abs=1e-6)  # the point lies in big's footprint


def test_readme_shows_these_queries() -> None:
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    if "current_floor_plans" not in readme:
        pytest.skip(
            "README.md has no analyst SQL section yet (paste storage.analyst_queries.readme_markdown())"
        )
    blocks = [
        re.sub(r"\s+", " ", b).strip().rstrip(";") for b in re.findall(r"```sql\n(.*?)```", readme, re.S)
    ]
    for q in QUERIES:
        assert re.sub(r"\s+", " ", q.portable).strip() in blocks, q.title


@pytest.mark.postgres
def test_the_analyst_role_reads_views_but_not_contributor_ids(
    city: Repository, engine: Engine, db_url: str
) -> None:
    if not is_postgres(db_url):
        pytest.skip("the analyst role exists on PostgreSQL only")
    with engine.connect() as c:
        c.execute(text("SET ROLE w2m_analyst"))
        n = c.scalar(text("SELECT count(*) FROM current_floor_plans"))
        assert n == 5
        for q in QUERIES:
            c.execute(text(q.postgis or q.portable)).all()
        for view in ("floor_plan_history", "current_doors", "current_furniture"):
            c.execute(text(f"SELECT * FROM {view}")).all()
        cols = {
            r[0]
            for r in c.execute(
                text(
                    "SELECT column_name FROM information_schema.columns WHERE table_name LIKE 'current%' OR table_name = 'floor_plan_history'"
                )
            )
        }
        assert "contributor_id" not in cols
        per_building = QUERIES[-1]
        assert _per_building([tuple(r) for r in c.execute(text(per_building.portable))]) == PER_BUILDING
        added = c.execute(
            text(
                "SELECT room_key, site, building, is_first_version, n_contributors FROM current_furniture "
                "WHERE room_key = 'big'"
            )
        ).all()
        assert [tuple(r) for r in added] == [("big", "zurich", "HB", True, 2)]
        for table in ("recordings", "walks", "floor_plans", "rooms", "sites", "buildings", "plan_walks"):
            with pytest.raises(ProgrammingError, match="permission denied"):
                c.execute(text(f"SELECT * FROM {table} LIMIT 1"))
            c.rollback()
            c.execute(text("SET ROLE w2m_analyst"))
