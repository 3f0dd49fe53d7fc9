"""Failures an operator can act on: a database that stays away, a nightly that could not finish."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from storage.settings import get_settings
from tests.flows.helpers import make_inbox

runner = CliRunner()
AWAY = "postgresql+psycopg://w2m:s3cret@127.0.0.1:1/plans"  # nothing listens on port 1


@pytest.fixture
def database_away(w2m_env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import storage.engine

    monkeypatch.setenv("W2M_DATABASE_URL", AWAY)
    monkeypatch.setattr(storage.engine, "CONNECT_RETRY_DELAYS_S", (0.05, 0.05, 0.05))
    get_settings.cache_clear()


@pytest.mark.usefixtures("database_away")
@pytest.mark.parametrize(
    "args", [["plans", "list"], ["ingest", "INBOX"], ["db", "check"], ["plans", "show", "r"]]
)
def test_an_unreachable_database_is_one_line_naming_it_and_status_1(args: list[str], tmp_path: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"r": 1})
    r = runner.invoke(app, [str(inbox) if a == "INBOX" else a for a in args])
    assert r.exit_code == 1, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.output, r.output
    assert lines[0].startswith(
        "w2m: error: cannot reach the database postgresql+psycopg://w2m:***@127.0.0.1:1/plans"
    )
    assert "after 4 attempts" in lines[0] and "s3cret" not in r.output


@pytest.mark.usefixtures("prefect_api")
def test_a_failed_nightly_still_prints_its_summary_and_problems(
    tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    not_a_folder = tmp_path / "a-file"
    not_a_folder.write_text("the blob store cannot live under a file")
    monkeypatch.setenv("W2M_BLOB_ROOT", str(not_a_folder / "blobs"))
    get_settings.cache_clear()
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1}, broken={"empty.csv": "room-a"})
    r = runner.invoke(app, ["nightly", str(inbox)])  # the room's task is retried (1, 2, 4 s), then fails
    assert r.exit_code == 1, r.output
    assert "erased on request" in r.stdout  # the ingest table
    assert "reconstruct" in r.stdout
    assert "failed " in r.stdout and "cannot write a blob" in r.stdout  # each failure with its reason
    assert "w2m: error: 2 files and 0 rooms failed" in r.stderr
