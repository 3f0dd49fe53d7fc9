"""Faults: a run killed mid-batch and re-run, the database away for a moment, a big inbox with bad files."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import select
from sqlalchemy.engine import make_url

from flows.ingest import ingest
from flows.nightly import nightly
from storage.repository import Repository
from storage.schema import RecordingRow, WalkRow
from storage.settings import StorageSettings
from tests.flows.helpers import BROKEN, TcpProxy, count_rows, make_inbox, room_walks, run_w2m_and_kill
from w2m_core.recordings import write_walk_csv
from w2m_core.types import Walk

pytestmark = [pytest.mark.usefixtures("prefect_api"), pytest.mark.slow]


def _invariants(repo: Repository, n_rooms: int, n_recordings: int, n_walks: int) -> None:
    c = repo.counts()
    assert (c["rooms"], c["recordings"], c["walks"]) == (n_rooms, n_recordings, n_walks)
    with repo._read() as s:  # every accepted recording has exactly one walk: nothing half-written
        accepted = s.scalars(select(RecordingRow.id).where(RecordingRow.status == "accepted")).all()
        walked = s.scalars(select(WalkRow.recording_id)).all()
    assert sorted(accepted) == sorted(walked)


def test_killed_mid_ingest_then_rerun(tmp_path: Path, w2m_env: Path) -> None:
    rooms = {f"room-{k:02d}": 3 for k in range(30)}
    inbox = make_inbox(tmp_path / "inbox", rooms, broken={"empty.csv": "room-03"})
    db = w2m_env / "walk2map.db"
    run_w2m_and_kill(["nightly", str(inbox)], db, "walks", 1)
    at_kill = count_rows(db, "walks")
    assert 1 <= at_kill < 90, "the kill should land mid-batch"
    s = nightly(str(inbox))
    assert s.ingest.n_ingested + s.ingest.n_quarantined + s.ingest.n_skipped == 91 and s.ingest.n_failed == 0
    with Repository.open(StorageSettings(data_dir=w2m_env)) as repo:
        _invariants(repo, 30, 91, 90)
        assert repo.counts()["plan_versions"] == 30
        assert all(p.version == 1 for p in repo.current_plans())


def test_killed_mid_reconstruct_then_rerun(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k:02d}": 1 for k in range(24)})
    assert ingest(str(inbox)).n_ingested == 24
    db = w2m_env / "walk2map.db"
    run_w2m_and_kill(["reconstruct", "--batch-size", "2"], db, "floor_plans", 1)
    at_kill = count_rows(db, "floor_plans")
    assert 1 <= at_kill < 24, "the kill should land mid-batch"
    s = nightly(str(inbox))
    assert s.reconstruct.n_planned == 24 - at_kill  # only the interrupted and unplanned rooms
    with Repository.open(StorageSettings(data_dir=w2m_env)) as repo:
        assert repo.counts()["plan_versions"] == 24  # no duplicate versions
        assert all(len(repo.plan_history(k)) == 1 for k in (p.room_key for p in repo.current_plans()))


def test_thousand_files_some_broken_all_good_ones_land(tmp_path: Path, w2m_env: Path) -> None:
    inbox = tmp_path / "inbox"
    base = room_walks(0, 1)[0]
    rng = np.random.default_rng(5)
    n_good, n_bad = 0, 0
    for k in range(1000):
        room = inbox / f"room-{k % 40:02d}"
        room.mkdir(parents=True, exist_ok=True)
        if k % 25 == 7:  # 40 broken files of six kinds, each with different bytes
            name = sorted(BROKEN)[n_bad % len(BROKEN)]
            data = BROKEN[name]
            data = data + b"\n" * (n_bad + 1) if not name.endswith(".gz") and data else data + bytes([n_bad])
            (room / f"bad-{k:04d}-{name}").write_bytes(data)
            n_bad += 1
        else:
            shift = rng.uniform(-1, 1, 2)
            write_walk_csv(Walk(base.t_s, base.xy_m + shift), room / f"walk-{k:04d}.csv")
            n_good += 1
    s = ingest(str(inbox))
    assert s.n_failed == 0 and s.n_files == 1000
    assert s.n_ingested == n_good, s.quarantined
    assert s.n_quarantined == n_bad and all(why for why in s.quarantined.values())
    with Repository.open(StorageSettings(data_dir=w2m_env)) as repo:
        _invariants(repo, 40, 1000, n_good)


# ---------------------------------------------------------------- the database away for a moment


@pytest.fixture
def pg_behind_proxy() -> Iterator[tuple[str, TcpProxy]]:
    from storage.engine import make_engine
    from storage.migrate import upgrade
    from tests.storage.helpers import create_pg_database

    url, drop = create_pg_database("w2m_fault")
    eng = make_engine(url)
    upgrade(eng)
    eng.dispose()
    u = make_url(url)
    proxy = TcpProxy(u.host or "127.0.0.1", u.port or 5432)
    try:
        yield u.set(host="127.0.0.1", port=proxy.port).render_as_string(hide_password=False), proxy
    finally:
        proxy.down()
        drop()


def test_database_away_for_a_moment_is_retried(
    tmp_path: Path, w2m_env: Path, pg_behind_proxy: tuple[str, TcpProxy]
) -> None:
    url, proxy = pg_behind_proxy
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 2 for k in range(6)})
    proxy.down()
    threading.Timer(2.0, proxy.up).start()  # back before the retries run out (1 + 2 + 4 s)
    s = ingest(str(inbox), url, str(tmp_path / "blobs"))
    assert (s.n_ingested, s.n_failed) == (12, 0)

    # away in the middle of a run: the files already written stay whole, the rest are retried
    more = make_inbox(tmp_path / "more", {f"room-{k}": 3 for k in range(6, 16)}, seed=8)
    with Repository.open(StorageSettings(database_url=url, blob_root=tmp_path / "blobs")) as repo:

        def blip() -> None:
            deadline = time.monotonic() + 120
            while repo.counts()["walks"] < 13 and time.monotonic() < deadline:
                time.sleep(0.01)
            proxy.down()
            time.sleep(1.5)
            proxy.up()

        t = threading.Thread(target=blip)
        t.start()
        s2 = ingest(str(more), url, str(tmp_path / "blobs"))
        t.join()
        assert (s2.n_ingested, s2.n_failed) == (30, 0)
        _invariants(repo, 16, 42, 42)


def test_database_away_for_good_fails_clearly_and_writes_nothing(
    tmp_path: Path, w2m_env: Path, pg_behind_proxy: tuple[str, TcpProxy]
) -> None:
    url, proxy = pg_behind_proxy
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1})
    proxy.down()
    t0 = time.monotonic()
    with pytest.raises(Exception, match=r"(?i)connect|database|refused") as info:
        ingest(str(inbox), url, str(tmp_path / "blobs"))
    assert time.monotonic() - t0 >= 7.0  # it tried 1 + 3 times, 1, 2 and 4 s apart
    assert "127.0.0.1" in str(info.value) or "database" in str(info.value).lower()
    proxy.up()
    with Repository.open(StorageSettings(database_url=url, blob_root=tmp_path / "blobs")) as repo:
        assert repo.counts() == {
            "rooms": 0,
            "recordings": 0,
            "quarantined": 0,
            "walks": 0,
            "plan_versions": 0,
        }
