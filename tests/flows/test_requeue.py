"""``w2m requeue``: quarantined files read again from the inbox, their outcome stored in the same rows."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from flows.ingest import ingest
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox
from w2m_core.recordings import ReadLimits

pytestmark = pytest.mark.usefixtures("prefect_api")
runner = CliRunner()


def test_requeue_reads_quarantined_files_again_and_keeps_their_rows(
    tmp_path: Path, w2m_env: Path, run_settings: StorageSettings
) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 2, "room-b": 1}, broken={"empty.csv": "room-b"})
    # as if an older walk2map had a limit too tight for these walks: they are quarantined
    first = ingest(str(inbox), limits=ReadLimits(max_rows=10))
    assert (first.n_ingested, first.n_quarantined) == (0, 4)
    settings = run_settings
    with Repository.open(settings) as repo:
        before = {r.sha256: r.recording_id for r in repo.quarantined_recordings()}
    assert runner.invoke(app, ["ingest", str(inbox)]).output.count("seen before") >= 1  # not read again

    r = runner.invoke(app, ["requeue", str(inbox)])
    assert r.exit_code == 2 and "--room, --file, --reason, or --all" in r.stderr

    r = runner.invoke(app, ["requeue", str(inbox), "--room", "room-a"])
    assert r.exit_code == 0, r.output
    assert (
        "2 quarantined recording(s) sent back" in r.output
        and "2 now accepted, 0 still quarantined" in r.output
    )
    r = runner.invoke(app, ["requeue", str(inbox), "--reason", "max_rows"])  # room-b's walk: the same reason
    assert r.exit_code == 0, r.output
    assert "1 quarantined recording(s) sent back" in r.output and "1 now accepted" in r.output
    r = runner.invoke(app, ["requeue", str(inbox), "--file", "empty.csv"])  # still bad: quarantined again
    assert r.exit_code == 0, r.output
    assert "0 now accepted, 1 still quarantined" in r.output and "empty" in r.output

    with Repository.open(settings) as repo:
        recs = {r.sha256: r for key in ("room-a", "room-b") for r in repo.recordings_of_room(key)}
        assert {sha: rec.recording_id for sha, rec in recs.items()} == before  # the same rows
        assert sorted(r.status for r in recs.values()) == ["accepted", "accepted", "accepted", "quarantined"]
        (bad,) = repo.quarantined_recordings()
        assert "empty" in (bad.error or "") and "max_rows" not in (bad.error or "")
        assert len(repo.walks_of_room("room-a")) == 2 and len(repo.walks_of_room("room-b")) == 1
    assert runner.invoke(app, ["reconstruct"]).exit_code == 0
    with Repository.open(settings) as repo:
        assert {p.room_key for p in repo.current_plans()} == {"room-a", "room-b"}
