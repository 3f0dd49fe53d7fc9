"""Each ingest run counts what it did itself: two runs over one inbox at once never count a file twice."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from flows.ingest import ingest, ingest_file
from storage.inbox import scan_inbox
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox

pytestmark = pytest.mark.usefixtures("prefect_api")


def test_a_file_stored_by_another_run_meanwhile_is_skipped(
    tmp_path: Path, run_settings: StorageSettings
) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1}, broken={"empty.csv": "room-a"})
    good, bad = sorted(scan_inbox(str(inbox)), key=lambda f: f.name != "walk-1.csv")
    with Repository.open(run_settings) as repo:
        repo.ensure_room("room-a")
    assert ingest_file(good, run_settings, run_token="run-a").outcome == "ingested"
    assert ingest_file(good, run_settings, run_token="run-a").outcome == "ingested"  # its own retry
    assert ingest_file(good, run_settings, run_token="run-b").outcome == "skipped"  # another run's row
    assert ingest_file(bad, run_settings, run_token="run-a").outcome == "quarantined"
    assert ingest_file(bad, run_settings, run_token="run-b").outcome == "skipped"


def test_two_runs_at_once_count_every_file_once(tmp_path: Path, run_settings: StorageSettings) -> None:
    rooms = {f"room-{k:02d}": 2 for k in range(12)}
    inbox = make_inbox(tmp_path / "inbox", rooms, broken={"empty.csv": "room-03"})
    start = threading.Barrier(2)

    def run(_: int) -> tuple[int, int, int, int]:
        start.wait(timeout=60)
        s = ingest(str(inbox))
        return s.n_ingested, s.n_quarantined, s.n_skipped, s.n_failed

    with ThreadPoolExecutor(2) as pool:
        (i1, q1, k1, f1), (i2, q2, k2, f2) = pool.map(run, range(2))
    assert (f1, f2) == (0, 0)
    assert (i1 + i2, q1 + q2) == (24, 1)  # each file counted by exactly one run
    assert i1 + q1 + k1 == i2 + q2 + k2 == 25
    with Repository.open(run_settings) as repo:
        assert (repo.counts()["recordings"], repo.counts()["walks"]) == (25, 24)
