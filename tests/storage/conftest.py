"""Databases for the storage tests: SQLite always, PostgreSQL + PostGIS when configured.

PostgreSQL tests read an admin URL from ``W2M_TEST_POSTGRES_URL`` (for example
``postgresql+psycopg://postgres@127.0.0.1:5432/postgres``); they create one database per test module
(dropped afterwards) and empty its tables after every test. Without the variable they are skipped,
unless ``W2M_REQUIRE_POSTGRES=1`` (CI), which turns the skip into a failure.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import Engine, text

from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.migrate import upgrade
from storage.repository import Repository
from tests.storage.helpers import KEY, TABLES, create_pg_database


@pytest.fixture(scope="module", params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def backend(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("template") / "w2m.db"
    eng = make_engine(f"sqlite:///{path}")
    upgrade(eng)
    eng.dispose()
    return path


@pytest.fixture(scope="module")
def pg_module_url(backend: str) -> Iterator[str | None]:
    if backend != "postgres":
        yield None
        return
    url, drop = create_pg_database()
    eng = make_engine(url)
    try:
        upgrade(eng)
    finally:
        eng.dispose()
    yield url
    drop()


@pytest.fixture
def db_url(backend: str, pg_module_url: str | None, sqlite_template: Path, tmp_path: Path) -> Iterator[str]:
    """A migrated database of its own for one test."""
    if backend == "sqlite":
        p = tmp_path / "w2m.db"
        shutil.copy(sqlite_template, p)
        yield f"sqlite:///{p}"
        return
    assert pg_module_url is not None
    yield pg_module_url
    eng = make_engine(pg_module_url)
    with eng.begin() as c:
        c.execute(text(f"TRUNCATE {', '.join(TABLES)} RESTART IDENTITY CASCADE"))
    eng.dispose()


@pytest.fixture
def empty_url(backend: str, tmp_path: Path) -> Iterator[str]:
    """An empty database (no schema) of its own for one test."""
    if backend == "sqlite":
        yield f"sqlite:///{tmp_path / 'empty.db'}"
        return
    url, drop = create_pg_database("w2m_empty")
    yield url
    drop()


@pytest.fixture
def engine(db_url: str) -> Iterator[Engine]:
    eng = make_engine(db_url)
    yield eng
    eng.dispose()


@pytest.fixture
def repo(engine: Engine, tmp_path: Path) -> Repository:
    return Repository(engine, LocalBlobStore(tmp_path / "blobs"), KEY)
