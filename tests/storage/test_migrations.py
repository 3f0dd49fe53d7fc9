"""Migrations on both backends: empty to head, no drift, one step down and up again."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from sqlalchemy import Engine, inspect, text

from storage.engine import make_engine
from storage.migrate import check, current_revision, downgrade, ensure_schema, head_revision, upgrade
from w2m_core.errors import StorageError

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
