"""Settings, the contributor key and the blob store."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest

from storage.blobs import LocalBlobStore
from storage.engine import normalise_url
from storage.repository import Repository
from storage.settings import StorageSettings
from w2m_core.errors import StorageError


def test_defaults_live_in_the_data_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("W2M_DATABASE_URL", "W2M_BLOB_ROOT", "W2M_CONTRIBUTOR_KEY"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("W2M_DATA_DIR", str(tmp_path))
    s = StorageSettings()
    assert s.resolved_database_url() == f"sqlite:///{tmp_path / 'walk2map.db'}"
    assert s.resolved_blob_root() == tmp_path / "blobs"
    key = s.contributor_key_bytes()
    assert len(key) == 64 and StorageSettings().contributor_key_bytes() == key
    assert stat.S_IMODE((tmp_path / "contributor.key").stat().st_mode) == 0o600


def test_environment_overrides(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("W2M_DATABASE_URL", "postgresql://u@h/db")
    monkeypatch.setenv("W2M_BLOB_ROOT", str(tmp_path / "b"))
    monkeypatch.setenv("W2M_CONTRIBUTOR_KEY", "short")
    s = StorageSettings()
    assert s.resolved_database_url() == "postgresql://u@h/db"
    assert normalise_url(s.resolved_database_url()).drivername == "postgresql+psycopg"
    assert s.resolved_blob_root() == tmp_path / "b"
    with pytest.raises(StorageError, match="16 characters"):
        s.contributor_key_bytes()
    with pytest.raises(StorageError, match="not supported"):
        normalise_url("mysql://u@h/db")


def test_repository_open_upgrades_an_empty_default_database(tmp_path: Path) -> None:
    s = StorageSettings(data_dir=tmp_path)
    with Repository.open(s) as repo:
        repo.ensure_room("r1")
        assert repo.get_room("r1").room_key == "r1"
        a = repo.pseudonymise("device-1")
        assert a == repo.pseudonymise("device-1") != repo.pseudonymise("device-2")
    assert (tmp_path / "walk2map.db").exists()


def test_blob_store_is_content_addressed(tmp_path: Path) -> None:
    store = LocalBlobStore(tmp_path)
    sha = store.put(b"hello")
    assert store.put(b"hello") == sha and store.get(sha) == b"hello"
    assert store.path_of(sha) == tmp_path / sha[:2] / sha[2:4] / sha
    store.path_of(sha).write_bytes(b"tampered")
    with pytest.raises(StorageError, match="damaged"):
        store.get(sha)
    assert store.delete(sha) and not store.exists(sha) and not store.delete(sha)
    with pytest.raises(StorageError, match="sha256"):
        store.path_of("../../etc/passwd")


@pytest.mark.postgres
def test_postgres_connections_time_out_instead_of_hanging(db_url: str, backend: str) -> None:
    """Keepalives and a TCP user timeout reach libpq, so a vanished server fails a query, not hangs it."""
    from storage.engine import POSTGRES_CONNECT_ARGS, make_engine

    if backend != "postgres":
        pytest.skip("libpq settings: PostgreSQL only")
    eng = make_engine(db_url)
    try:
        raw = eng.raw_connection()
        try:
            params = raw.driver_connection.info.get_parameters()  # type: ignore[union-attr]
        finally:
            raw.close()
    finally:
        eng.dispose()
    assert {k: params.get(k) for k in POSTGRES_CONNECT_ARGS} == {
        k: str(v) for k, v in POSTGRES_CONNECT_ARGS.items()
    }
