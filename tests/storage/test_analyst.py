"""Analyst views and queries on both backends; the read-only role on PostgreSQL."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from sqlalchemy import Engine, text
from sqlalchemy.exc import ProgrammingError

from storage.analyst_queries import QUERIES
from storage.repository import Repository
from tests.storage.helpers import box_plan, ingest_walk, is_postgres
from w2m_core.geo import Georeference


@pytest.fixture
def city(repo: Repository) -> Repository:
    """big: 6x5 m, 2 doors, next to the point; small: 4x3 m, 1 door, 120 m east; far: 30 km away;
    worse: two versions, confidence falling; local: not georeferenced."""
    repo.ensure_room("big", Georeference(8.5417, 47.3769))
    repo.ensure_room("small", Georeference(8.5433, 47.3769))
    repo.ensure_room("far", Georeference(8.9, 47.5))
    repo.ensure_room("worse", Georeference(8.5417, 47.3771))
    repo.ensure_room("local")
    repo.save_plan(
        "big", box_plan(6, 5, n_doors=2, confidence=0.9), walk_ids=[ingest_walk(repo, "big")], param_hash="p"
    )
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
    else:
        assert keys == ["small"] and len(rows) == 1 and '"LineString"' in str(rows[0][4])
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
        for table in ("recordings", "walks", "floor_plans", "rooms"):
            with pytest.raises(ProgrammingError, match="permission denied"):
                c.execute(text(f"SELECT * FROM {table} LIMIT 1"))
            c.rollback()
            c.execute(text("SET ROLE w2m_analyst"))
