"""Erasure: `w2m forget --contributor ID`."""

from __future__ import annotations

from pathlib import Path

import pytest
from sqlalchemy import Engine, func, select, text
from typer.testing import CliRunner

from storage.repository import Repository
from storage.schema import RecordingRow, WalkRow
from storage.settings import get_settings
from tests.storage.helpers import KEY, box_plan, ingest_walk


def _plan_both(repo: Repository) -> tuple[int, int]:
    a = ingest_walk(repo, "r1", contributor="alice-phone")
    b = ingest_walk(repo, "r1", contributor="bob-phone")
    repo.save_plan("r1", box_plan(n_walks=2), walk_ids=[a, b], param_hash="p")
    return a, b


def test_forget_deletes_recordings_walks_blobs_and_marks_rooms(repo: Repository, engine: Engine) -> None:
    a, b = _plan_both(repo)
    other = ingest_walk(repo, "r2", contributor="bob-phone")
    repo.save_plan("r2", box_plan(), walk_ids=[other], param_hash="p")
    alice_rec = repo.recordings_of_room("r1")[0]
    assert repo.blobs.exists(alice_rec.sha256)

    report = repo.forget_contributor("alice-phone")
    assert (report.n_recordings, report.n_walks, report.n_blobs) == (1, 1, 1)
    assert report.rooms == ("r1",) and report.contributor_id == repo.pseudonymise("alice-phone")
    assert not repo.blobs.exists(alice_rec.sha256)
    with engine.connect() as c:
        pid = repo.pseudonymise("alice-phone")
        assert (
            c.scalar(select(func.count()).select_from(RecordingRow).where(RecordingRow.contributor_id == pid))
            == 0
        )
        assert c.scalar(select(func.count()).select_from(WalkRow).where(WalkRow.id == a)) == 0
    assert repo.rooms_needing_replan() == ["r1"]
    old = repo.current_plan("r1")
    assert old is not None and old.summary.has_erased_inputs and old.walk_ids == (None, b)

    # the re-plan (flows) uses the remaining walks and supersedes the old version
    remaining = [w.walk_id for w in repo.walks_of_room("r1")]
    assert remaining == [b]
    saved = repo.save_plan("r1", box_plan(), walk_ids=remaining, param_hash="p")
    assert saved.created and saved.version == 2
    assert repo.rooms_needing_replan() == []
    cur = repo.current_plan("r1")
    assert cur is not None and not cur.summary.has_erased_inputs
    assert repo.forget_contributor("alice-phone").n_recordings == 0  # idempotent


def test_forget_cli(
    repo: Repository,
    db_url: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    request: pytest.FixtureRequest,
) -> None:
    import typer

    from flows.cli_db import db_app, forget_cmd

    _plan_both(repo)
    monkeypatch.setenv("W2M_DATABASE_URL", db_url)
    monkeypatch.setenv("W2M_BLOB_ROOT", str(tmp_path / "blobs"))
    monkeypatch.setenv("W2M_CONTRIBUTOR_KEY", KEY.decode())
    get_settings.cache_clear()
    request.addfinalizer(get_settings.cache_clear)
    app = typer.Typer()
    app.command("forget")(forget_cmd)
    app.add_typer(db_app, name="db")
    res = CliRunner().invoke(app, ["forget", "--contributor", "bob-phone", "--yes"])
    assert res.exit_code == 0, res.output
    assert "1 recording" in res.output and "r1" in res.output
    assert [w.walk_id for w in repo.walks_of_room("r1")] != []
    res = CliRunner().invoke(app, ["db", "upgrade"])
    assert res.exit_code == 0, res.output
    with repo.engine.connect() as c:
        assert c.execute(text("SELECT count(*) FROM recordings")).scalar() == 1
