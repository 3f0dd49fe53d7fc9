"""Migrations on both backends: empty to head, no drift, one step down and up again, data kept."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
import shapely
from shapely.geometry import Polygon
from sqlalchemy import Engine, inspect, text

from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.migrate import check, current_revision, downgrade, ensure_schema, head_revision, upgrade
from storage.repository import Repository
from tests.storage.conftest import KEY
from tests.storage.helpers import box_plan, ingest_walk
from w2m_core.errors import StorageError
from w2m_core.geo import Georeference
from w2m_core.pipeline import plan_walks
from w2m_core.testing import moved_walk, rectangle_loop
from w2m_core.types import GeoAnchor

VIEWS = {"current_floor_plans", "floor_plan_history", "current_doors", "current_furniture"}


@pytest.fixture
def empty_engine(empty_url: str) -> Iterator[Engine]:
    eng = make_engine(empty_url)
    yield eng
    eng.dispose()


def _views(engine: Engine) -> set[str]:
    return set(inspect(engine).get_view_names())


def test_upgrade_from_empty_to_head_and_no_drift(empty_engine: Engine) -> None:
    assert current_revision(empty_engine) is None
    upgrade(empty_engine)
    assert current_revision(empty_engine) == head_revision()
    tables = set(inspect(empty_engine).get_table_names())
    assert {"rooms", "recordings", "walks", "floor_plans", "confidence_grids", "plan_walks"} <= tables
    assert _views(empty_engine) >= VIEWS
    check(empty_engine)  # `alembic check`: the models and the migrations agree


def test_downgrade_one_step_and_upgrade_again(empty_engine: Engine) -> None:
    upgrade(empty_engine)
    downgrade(empty_engine)
    assert current_revision(empty_engine) == "0006"
    assert "ingest_run" not in {c["name"] for c in inspect(empty_engine).get_columns("recordings")}
    downgrade(empty_engine)
    assert current_revision(empty_engine) == "0005"
    assert "requeued_at" not in {c["name"] for c in inspect(empty_engine).get_columns("recordings")}
    downgrade(empty_engine)
    assert current_revision(empty_engine) == "0004"
    assert "erased_recordings" not in inspect(empty_engine).get_table_names()
    assert _views(empty_engine) >= VIEWS
    downgrade(empty_engine, "0001")
    assert current_revision(empty_engine) == "0001"
    assert not (_views(empty_engine) & VIEWS)
    upgrade(empty_engine)
    assert current_revision(empty_engine) == head_revision()
    assert _views(empty_engine) >= VIEWS
    downgrade(empty_engine, "base")
    assert current_revision(empty_engine) is None
    assert "floor_plans" not in inspect(empty_engine).get_table_names()
    upgrade(empty_engine)
    check(empty_engine)


def test_ensure_schema_upgrades_only_an_empty_database(empty_engine: Engine) -> None:
    ensure_schema(empty_engine)
    assert current_revision(empty_engine) == head_revision()
    ensure_schema(empty_engine)  # at head: nothing to do
    downgrade(empty_engine)
    with pytest.raises(StorageError, match="w2m db upgrade"):
        ensure_schema(empty_engine)


def test_runs_that_find_an_empty_database_at_once_migrate_it_one_after_the_other(empty_url: str) -> None:
    """Two nightly runs on a new installation: each thread ensures the schema on its own engine."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    n = 4
    start = threading.Barrier(n)

    def ensure(_: int) -> str | None:
        eng = make_engine(empty_url)
        try:
            start.wait(timeout=30)
            ensure_schema(eng)
            return current_revision(eng)
        finally:
            eng.dispose()

    pool = ThreadPoolExecutor(n)
    try:
        done = [pool.submit(ensure, k) for k in range(n)]
        assert [f.result(timeout=120) for f in done] == [
            head_revision()
        ] * n  # no thread waits on another for good
    finally:
        pool.shutdown(wait=False)


def test_ensure_schema_refuses_a_foreign_database(empty_engine: Engine) -> None:
    with empty_engine.begin() as c:
        c.execute(text("CREATE TABLE somebody_elses (id INTEGER PRIMARY KEY)"))
    with pytest.raises(StorageError, match="no walk2map schema"):
        ensure_schema(empty_engine)


def test_sqlite_pragmas(tmp_path: object) -> None:
    eng = make_engine(f"sqlite:///{tmp_path}/p.db")
    with eng.connect() as c:
        assert c.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert c.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
        assert c.exec_driver_sql("PRAGMA busy_timeout").scalar() == 30000
    eng.dispose()


def test_walk_frames_and_registrations_move_between_json_and_columns(
    empty_engine: Engine, tmp_path: Path
) -> None:
    """0003 moves a walk's north-up flag and anchor, and a plan's registration, out of JSON into
    typed columns; one step down puts them back, and up again gives the same records."""
    upgrade(empty_engine)
    repo = Repository(empty_engine, LocalBlobStore(tmp_path / "blobs"), KEY)
    repo.ensure_room("r1")
    anchor = GeoAnchor(8.5418, 47.3770)
    ids = [ingest_walk(repo, "r1", salt=str(k), anchor=anchor if k == 0 else None) for k in range(2)]
    loop = rectangle_loop(5.0, 3.0)
    plan = plan_walks([loop, moved_walk(loop, 90.0, (20.0, 3.0))])
    assert plan.registration is not None
    repo.save_plan("r1", plan, walk_ids=ids, param_hash="p")

    def state() -> tuple[object, ...]:
        walks = repo.walks_of_room("r1")
        stored = repo.current_plan("r1")
        assert stored is not None and stored.plan.registration is not None
        reg = stored.plan.registration
        return (
            [(w.frame.north_up, w.frame.anchor) for w in walks],
            reg.scores.tolist(),
            reg.margins.tolist(),
            reg.fused.tolist(),
            stored.plan.extra,
        )

    before = state()
    assert before[0] == [(True, anchor), (False, None)]
    assert before[1] == pytest.approx(plan.registration.scores.tolist())
    downgrade(empty_engine, "0002")
    with empty_engine.connect() as conn:
        odometry = [
            json.loads(r[0]) if isinstance(r[0], str) else r[0]
            for r in conn.execute(text("SELECT odometry FROM walks ORDER BY id"))
        ]
        (extra,) = conn.execute(text("SELECT extra FROM floor_plans")).one()
        extra = json.loads(extra) if isinstance(extra, str) else extra
        assert "fused" not in {c["name"] for c in inspect(conn).get_columns("plan_walks")}
    assert odometry[0]["north_up"] is True and odometry[0]["anchor_lon_deg"] == pytest.approx(8.5418)
    assert odometry[1]["north_up"] is False and "anchor_lon_deg" not in odometry[1]
    assert extra["registration_scores"] == pytest.approx(plan.registration.scores.tolist())
    assert extra["walks_not_fused"] == list(plan.registration.walks_not_fused)
    upgrade(empty_engine)
    assert state() == before


_ADDED = ("site", "building", "is_first_version", "n_contributors")


def _columns(engine: Engine) -> dict[str, list[str]]:
    insp = inspect(engine)
    return {view: [c["name"] for c in insp.get_columns(view)] for view in sorted(VIEWS)}


def _added(engine: Engine) -> list[tuple[object, ...]]:
    """What 0004 adds, per row of every view."""
    out: list[tuple[object, ...]] = []
    cols = ", ".join(_ADDED)
    with engine.connect() as c:
        for view, order in (
            ("current_floor_plans", "room_key"),
            ("floor_plan_history", "room_key, version"),
            ("current_doors", "room_key, door_index"),
            ("current_furniture", "room_key, furniture_index"),
        ):
            rows = c.execute(text(f"SELECT '{view}', room_key, version, {cols} FROM {view} ORDER BY {order}"))
            out += [(*r[:5], bool(r[5]), r[6]) for r in rows]
    return out


def _clockwise(gj: str, digits: int) -> str:
    """A GeoJSON polygon text as writers before 0004 left it: exterior clockwise, ``digits`` decimals."""
    obj = json.loads(gj)
    ring = [[round(c + 1e-9, digits) for c in xy] for xy in obj["coordinates"][0]]
    if Polygon(ring).exterior.is_ccw:
        ring = ring[::-1]
    return json.dumps({"type": "Polygon", "coordinates": [ring]}, separators=(",", ":"))


def test_0004_adds_place_first_version_and_contributors_and_goes_back(
    empty_engine: Engine, tmp_path: Path
) -> None:
    """0004: every view row gains site, building, is_first_version and n_contributors after the
    columns it had; old clockwise geometry texts are rewound. One step down gives the views of 0002
    back (the same columns, the same rows); up again gives the same answers."""
    upgrade(empty_engine)  # today's code writes the rows, then the schema steps back to 0003
    repo = Repository(empty_engine, LocalBlobStore(tmp_path / "blobs"), KEY)
    repo.ensure_room("a", Georeference(8.5417, 47.3769), site="campus", building="north")
    repo.ensure_room("b")
    walks = [ingest_walk(repo, "a", contributor=c, salt=str(k)) for k, c in enumerate(["d1", "d2", "d1"])]
    repo.save_plan("a", box_plan(n_walks=1), walk_ids=walks[:1], param_hash="p")
    repo.save_plan("a", box_plan(n_walks=3, model_version="m2"), walk_ids=walks, param_hash="p")
    repo.save_plan(
        "b", box_plan(n_doors=2, furniture=False), walk_ids=[ingest_walk(repo, "b")], param_hash="p"
    )
    downgrade(empty_engine, "0003")
    before_cols = _columns(empty_engine)
    with empty_engine.begin() as c:
        for plan_id, gj, lonlat in c.execute(
            text("SELECT id, footprint_geojson, footprint_lonlat_geojson FROM floor_plans")
        ).all():
            c.execute(
                text(
                    "UPDATE floor_plans SET footprint_geojson = :g, footprint_lonlat_geojson = :w WHERE id = :i"
                ),
                {
                    "g": _clockwise(gj, 6),
                    "w": None if lonlat is None else _clockwise(lonlat, 9),
                    "i": plan_id,
                },
            )
        rows_before = c.execute(text("SELECT * FROM current_floor_plans ORDER BY room_key")).all()

    upgrade(empty_engine, "0004")
    assert current_revision(empty_engine) == "0004"
    after_cols = _columns(empty_engine)
    for view, cols in before_cols.items():
        assert after_cols[view] == cols + list(_ADDED), view
    added = _added(empty_engine)
    assert [r for r in added if r[0] == "current_floor_plans"] == [
        ("current_floor_plans", "a", 2, "campus", "north", False, 2),
        ("current_floor_plans", "b", 1, None, None, True, 1),
    ]
    assert [r for r in added if r[0] == "floor_plan_history"] == [
        ("floor_plan_history", "a", 1, "campus", "north", True, 1),
        ("floor_plan_history", "a", 2, "campus", "north", False, 2),
        ("floor_plan_history", "b", 1, None, None, True, 1),
    ]
    assert [r[1:] for r in added if r[0] == "current_doors"] == [
        ("a", 2, "campus", "north", False, 2),
        ("b", 1, None, None, True, 1),
        ("b", 1, None, None, True, 1),
    ]
    assert [r[1:] for r in added if r[0] == "current_furniture"] == [("a", 2, "campus", "north", False, 2)]
    with empty_engine.connect() as c:
        rows_after = c.execute(text("SELECT * FROM current_floor_plans ORDER BY room_key")).all()
        texts = c.execute(text("SELECT footprint_geojson, footprint_lonlat_geojson FROM floor_plans")).all()
    n = len(rows_before[0])
    for old, new in zip(rows_before, rows_after, strict=True):  # the former columns, unchanged but the texts
        differ = {k for k in range(n) if old[k] != new[k]}
        assert differ <= {
            before_cols["current_floor_plans"].index(c)
            for c in ("footprint_geojson", "footprint_lonlat_geojson")
        }
    for gj, lonlat in texts:
        assert shapely.from_geojson(gj).exterior.is_ccw
        if lonlat is not None:
            assert shapely.from_geojson(lonlat).exterior.is_ccw
            assert all(round(v, 7) == v for xy in json.loads(lonlat)["coordinates"][0] for v in xy)

    downgrade(empty_engine, "0003")
    assert current_revision(empty_engine) == "0003"
    assert _columns(empty_engine) == before_cols
    with empty_engine.connect() as c:
        assert len(c.execute(text("SELECT * FROM current_doors")).all()) == 3
    upgrade(empty_engine)
    assert _added(empty_engine) == added
    check(empty_engine)
