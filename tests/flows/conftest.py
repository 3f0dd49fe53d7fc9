"""Fixtures of the flow tests: a Prefect API for the session, and inboxes of simulated rooms."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from storage.settings import get_settings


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


def sqlite_url(data_dir: Path) -> str:
    return f"sqlite:///{data_dir / 'walk2map.db'}"


os.environ.setdefault("PREFECT_SERVER_ANALYTICS_ENABLED", "false")
