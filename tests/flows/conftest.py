"""Fixtures of the flow tests: a Prefect API for the session, and inboxes of simulated rooms."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from storage.settings import StorageSettings, get_settings


@pytest.fixture(scope="session")
def prefect_api() -> Iterator[None]:
    """A temporary local Prefect server (loopback) for the flows run in this test process."""
    from prefect.testing.utilities import prefect_test_harness

    with prefect_test_harness(server_startup_timeout=120):
        yield


@pytest.fixture
def w2m_env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """W2M_DATA_DIR (so the SQLite default and the blob store) in a folder of the test's own."""
    data = tmp_path / "w2m-data"
    monkeypatch.setenv("W2M_DATA_DIR", str(data))
    for var in ("W2M_DATABASE_URL", "W2M_BLOB_ROOT", "W2M_DASK_ADDRESS", "W2M_INBOX"):
        monkeypatch.delenv(var, raising=False)
    get_settings.cache_clear()
    yield data
    get_settings.cache_clear()


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """An empty plan database of the test's own: a SQLite file, or a new database on the PostgreSQL test server."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'plans.db'}"
        return
    from tests.storage.helpers import create_pg_database

    url, drop = create_pg_database("w2m_flows")
    yield url
    drop()


@pytest.fixture
def run_settings(
    database_url: str, tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> StorageSettings:
    """``W2M_DATABASE_URL`` (each backend of :func:`database_url`) and ``W2M_BLOB_ROOT`` set, as an operator's runs see them."""
    blobs = tmp_path / "blobs"
    monkeypatch.setenv("W2M_DATABASE_URL", database_url)
    monkeypatch.setenv("W2M_BLOB_ROOT", str(blobs))
    get_settings.cache_clear()
    return StorageSettings(database_url=database_url, blob_root=blobs)


def sqlite_url(data_dir: Path) -> str:
    return f"sqlite:///{data_dir / 'walk2map.db'}"


os.environ.setdefault("PREFECT_SERVER_ANALYTICS_ENABLED", "false")
