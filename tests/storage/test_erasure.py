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


def test_forget_leaves_tombstones_and_erased_data_is_never_taken_in_again(repo: Repository) -> None:
    from w2m_core.errors import ErasedDataError

    _plan_both(repo)
    (alice_rec,) = [
        r for r in repo.recordings_of_room("r1") if r.contributor_id == repo.pseudonymise("alice-phone")
    ]
    repo.forget_contributor("alice-phone")
    assert repo.erased_recordings([alice_rec.sha256, "0" * 64]) == {alice_rec.sha256}
    assert repo.is_erased_contributor("alice-phone") and not repo.is_erased_contributor("bob-phone")
    with repo.engine.connect() as c:  # the tombstones hold hashes only, never the raw device id
        rows = [
            tuple(r)
            for t in ("erased_recordings", "erased_contributors")
            for r in c.execute(text(f"SELECT * FROM {t}"))
        ]
    assert rows and not any("alice" in str(v) for row in rows for v in row)

    same_bytes = b"recording r1 alice-phone "  # the bytes ingest_walk gave alice's recording
    with pytest.raises(ErasedDataError, match="erased on request"):  # her bytes, from anyone
        repo.ingest_recording("r1", same_bytes, format="csv", contributor="carol", error="x")
    with pytest.raises(ErasedDataError, match="contributor"):  # new bytes of hers
        repo.ingest_recording(
            "r1", b"a new walk of alice", format="csv", contributor="alice-phone", error="x"
        )
    assert not repo.blobs.exists(alice_rec.sha256)
    assert len(repo.recordings_of_room("r1")) == 1
    again = repo.forget_contributor("alice-phone")  # forgetting twice is harmless
    assert again.n_recordings == 0


def test_the_sweep_removes_orphan_blobs_and_reports_missing_ones(repo: Repository) -> None:
    import os
    import time

    kept = ingest_walk(repo, "r1", contributor="bob-phone")
    assert kept
    (rec,) = repo.recordings_of_room("r1")
    old = repo.blobs.put(b"bytes of a run killed before its commit")  # a blob with no row
    young = repo.blobs.put(b"bytes an ingest is about to commit")
    past = time.time() - 7200
    os.utime(repo.blobs.path_of(old), (past, past))

    dry = repo.sweep_blobs(dry_run=True)
    assert (dry.n_blobs, dry.n_referenced) == (3, 1)
    assert set(dry.orphans) == {old, young} and dry.removed == () and dry.young_orphans == (young,)
    assert repo.blobs.exists(old)

    swept = repo.sweep_blobs()
    assert swept.removed == (old,) and not repo.blobs.exists(old) and repo.blobs.exists(young)
    assert repo.blobs.exists(rec.sha256) and swept.missing == ()
    assert repo.sweep_blobs(grace_s=0.0).removed == (young,)

    repo.blobs.delete(rec.sha256)  # a blob lost from the store: its row is reported, never dropped
    assert repo.sweep_blobs().missing == (rec.recording_id,)
    assert len(repo.recordings_of_room("r1")) == 1


def test_an_erased_blob_left_by_a_crash_goes_on_the_next_sweep(repo: Repository) -> None:
    _plan_both(repo)
    (alice_rec,) = [
        r for r in repo.recordings_of_room("r1") if r.contributor_id == repo.pseudonymise("alice-phone")
    ]
    data = repo.blobs.get(alice_rec.sha256)
    repo.forget_contributor("alice-phone")
    repo.blobs.put(data)  # as if the process died after the commit, before it removed the file
    swept = repo.sweep_blobs()  # whatever its age: erased bytes go at once
    assert swept.removed == (alice_rec.sha256,) and not repo.blobs.exists(alice_rec.sha256)
