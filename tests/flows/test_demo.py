"""``w2m demo`` end to end (three rooms), and its second run that stores nothing new."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from storage.repository import Repository
from storage.settings import StorageSettings

pytestmark = [pytest.mark.usefixtures("prefect_api"), pytest.mark.slow]


def test_demo_runs_and_reruns_deterministically(
    tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    db = tmp_path / "elsewhere" / "plans.db"
    blobs = tmp_path / "elsewhere" / "blobs"
    db.parent.mkdir()  # a database URL someone wrote names a folder that exists (test_cli_safety)
    monkeypatch.setenv("W2M_DATABASE_URL", f"sqlite:///{db}")
    monkeypatch.setenv("W2M_BLOB_ROOT", str(blobs))
    from storage.settings import get_settings

    get_settings.cache_clear()
    out = tmp_path / "demo"
    r = CliRunner().invoke(app, ["demo", "--out", str(out), "--rooms", "3"])
    assert r.exit_code == 0, r.output
    assert "ingest: 9 files, 8 ingested, 0 seen before, 1 quarantined" in r.output
    assert "4-phone-cut-off.txt" in r.output and "truncated" in r.output
    assert "stored plans" in r.output and "FROM current_floor_plans" in r.output
    assert "walks fused" in r.output and "3 / 3" in r.output
    pngs = sorted(p.stem for p in (out / "plans").glob("*.png"))
    rooms = sorted(d.name for d in (out / "inbox").iterdir() if d.is_dir())
    # the third room has a real ILC footprint where ../shared/data is present, a synthetic one elsewhere
    assert pngs == rooms and rooms[:2] == ["room-00-complex", "room-01-complex"] and len(rooms) == 3
    assert db.exists() and any(blobs.rglob("*"))  # W2M_DATABASE_URL and W2M_BLOB_ROOT honoured
    assert not (w2m_env / "walk2map.db").exists()

    again = CliRunner().invoke(app, ["demo", "--out", str(tmp_path / "demo-again"), "--rooms", "3"])
    assert again.exit_code == 0, again.output
    assert "ingest: 9 files, 0 ingested, 9 seen before, 0 quarantined" in again.output
    assert "still quarantined (seen before, unchanged) in room-00-complex" in again.output
    assert "4-phone-cut-off.txt" in again.output
    assert "0 new plan versions" in again.output
    with Repository.open(StorageSettings(database_url=f"sqlite:///{db}", blob_root=blobs)) as repo:
        assert repo.counts()["plan_versions"] == 3
        assert [p.n_walks for p in repo.current_plans()] == [3, 2, 3]


def test_demo_keeps_its_database_beside_its_output(
    tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    from storage.settings import get_settings

    monkeypatch.delenv("W2M_DATA_DIR")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "global"))  # where platformdirs would put it
    get_settings.cache_clear()
    out = tmp_path / "demo"
    r = CliRunner().invoke(app, ["demo", "--out", str(out), "--rooms", "1"])
    assert r.exit_code == 0, r.output
    data = out / "data"
    assert f"database sqlite:///{data / 'walk2map.db'}" in r.output
    assert (data / "walk2map.db").exists() and any((data / "blobs").rglob("*"))
    assert f"W2M_DATABASE_URL=sqlite:///{data / 'walk2map.db'}" in r.output  # the viewer's command
    assert r.output.rstrip().endswith(" serve")
    assert not (tmp_path / "global").exists()
    assert "W2M_DATA_DIR" not in os.environ  # the demo's setting does not outlive it
    with Repository.open(StorageSettings(data_dir=data)) as repo:
        assert repo.counts()["plan_versions"] == 1
