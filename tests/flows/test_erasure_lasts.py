"""``w2m forget`` then ``w2m nightly`` on the same inbox: nothing of the erased contributor comes back.

On SQLite and PostgreSQL, through the command line as an operator runs it.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox, room_walks
from w2m_core.recordings import write_walk_csv

pytestmark = pytest.mark.usefixtures("prefect_api")
runner = CliRunner()


def test_forget_then_nightly_takes_nothing_of_the_erased_contributor_in_again(
    tmp_path: Path, w2m_env: Path, run_settings: StorageSettings
) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 2, "room-b": 1})
    for walk in sorted((inbox / "room-a").glob("*.csv")) + sorted((inbox / "room-b").glob("*.csv")):
        who = "phone-0" if walk.name == "walk-1.csv" else "phone-1"  # phone-0 walked both rooms
        walk.with_name(walk.name + ".meta.json").write_text(json.dumps({"contributor": who}))
    r = runner.invoke(app, ["nightly", str(inbox)])
    assert r.exit_code == 0, r.output
    settings = run_settings
    with Repository.open(settings) as repo:
        assert repo.counts()["recordings"] == 3 and repo.counts()["plan_versions"] == 2

    r = runner.invoke(app, ["forget", "--contributor", "phone-0", "--yes"])
    assert r.exit_code == 0, r.output
    assert "erased 2 recording(s)" in r.output and "tombstones kept" in r.output

    # the inbox still holds phone-0's files, and phone-0 uploads a new one
    write_walk_csv(room_walks(5)[0], inbox / "room-b" / "walk-2.csv")
    (inbox / "room-b" / "walk-2.csv.meta.json").write_text(json.dumps({"contributor": "phone-0"}))
    r = runner.invoke(app, ["nightly", str(inbox)])
    assert r.exit_code == 0, r.output
    with Repository.open(settings) as repo:
        recs = [rec for key in ("room-a", "room-b") for rec in repo.recordings_of_room(key)]
        assert [rec.contributor_id for rec in recs] == [repo.pseudonymise("phone-1")]
        assert {w.walk_id for w in repo.walks_of_room("room-b")} == set()
        stored = repo.current_plan("room-a")
        assert stored is not None and stored.summary.n_walks == 1 and not stored.summary.has_erased_inputs
        names = {sha for sha, _ in repo.blobs.iter_blobs()}
        assert names == {recs[0].sha256}  # no blob of phone-0's is left, nor was one written again
    header = next(line for line in r.output.splitlines() if "erased on request" in line)
    counts = next(
        line
        for line in r.output.splitlines()[r.output.splitlines().index(header) :]
        if "│ " in line and any(c.isdigit() for c in line)
    )
    assert [c.strip() for c in counts.strip("│ ").split("│")][:6] == ["4", "0", "1", "0", "3", "0"]


def test_db_check_sweeps_an_orphan_blob_left_by_a_killed_run(
    tmp_path: Path, w2m_env: Path, run_settings: StorageSettings
) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1})
    assert runner.invoke(app, ["nightly", str(inbox)]).exit_code == 0
    with Repository.open(run_settings) as repo:
        orphan = repo.blobs.put(b"the bytes of an ingest killed between its blob and its commit")
        past = time.time() - 2 * 3600
        os.utime(repo.blobs.path_of(orphan), (past, past))
        r = runner.invoke(app, ["db", "check", "--dry-run"])
        assert r.exit_code == 0, r.output
        assert "1 orphan(s): would remove 1" in r.output and repo.blobs.exists(orphan)
        r = runner.invoke(app, ["db", "check"])
        assert r.exit_code == 0, r.output
        assert "removed 1" in r.output and not repo.blobs.exists(orphan)
        (rec,) = repo.recordings_of_room("room-a")
        repo.blobs.delete(rec.sha256)
        r = runner.invoke(app, ["db", "check"])
        assert r.exit_code == 1 and "miss their blob" in r.output
