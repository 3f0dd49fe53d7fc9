"""Two (or more) writers planning one room at the same moment, with real threads."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.records import SavedPlan
from storage.repository import Repository
from tests.storage.helpers import KEY, box_plan, ingest_walk

N_WRITERS = 6


def _race(db_url: str, tmp_path: Path, model_versions: list[str], walk_id: int) -> list[SavedPlan]:
    barrier = threading.Barrier(len(model_versions))

    def write(mv: str) -> SavedPlan:
        repo = Repository(
            make_engine(db_url), LocalBlobStore(tmp_path / "blobs"), KEY
        )  # one engine per writer
        try:
            plan = box_plan(model_version=mv)
            barrier.wait(timeout=30)
            return repo.save_plan("r1", plan, walk_ids=[walk_id], param_hash="p")
        finally:
            repo.close()

    with ThreadPoolExecutor(len(model_versions)) as pool:
        return list(pool.map(write, model_versions))


def test_concurrent_writers_get_distinct_consecutive_versions(
    repo: Repository, db_url: str, tmp_path: Path
) -> None:
    w = ingest_walk(repo, "r1")
    results = _race(db_url, tmp_path, [f"model-{k}" for k in range(N_WRITERS)], w)
    assert all(r.created for r in results)
    assert sorted(r.version for r in results) == list(range(1, N_WRITERS + 1))
    assert [h.version for h in repo.plan_history("r1")] == list(range(1, N_WRITERS + 1))


def test_concurrent_writers_with_the_same_inputs_write_one_version(
    repo: Repository, db_url: str, tmp_path: Path
) -> None:
    w = ingest_walk(repo, "r1")
    results = _race(db_url, tmp_path, ["same"] * N_WRITERS, w)
    assert sum(r.created for r in results) == 1
    assert {r.version for r in results} == {1}
    assert len(repo.plan_history("r1")) == 1


def test_concurrent_ingests_of_the_same_bytes_store_one_row_and_credit_one_run(
    repo: Repository, db_url: str, tmp_path: Path
) -> None:
    from tests.common import rectangle_loop

    repo.ensure_room("r1")
    barrier = threading.Barrier(N_WRITERS)

    def ingest(k: int) -> bool:
        mine = Repository(make_engine(db_url), LocalBlobStore(tmp_path / "blobs"), KEY)
        try:
            barrier.wait(timeout=30)
            info, walk = mine.ingest_recording(
                "r1",
                b"the same upload",
                format="csv",
                contributor="d",
                walk=rectangle_loop(),
                run_token=f"run-{k}",
            )
            assert walk is not None
            return info.created
        finally:
            mine.close()

    with ThreadPoolExecutor(N_WRITERS) as pool:
        created = list(pool.map(ingest, range(N_WRITERS)))
    assert sum(created) == 1
    assert repo.counts()["recordings"] == 1 and repo.counts()["walks"] == 1


def test_a_run_that_stored_a_recording_still_counts_it_on_a_retry(repo: Repository) -> None:
    from tests.common import rectangle_loop

    repo.ensure_room("r1")
    kw = {"format": "csv", "contributor": "d", "walk": rectangle_loop()}
    first, _ = repo.ingest_recording("r1", b"upload", run_token="run-a", **kw)  # type: ignore[arg-type]
    retry, _ = repo.ingest_recording("r1", b"upload", run_token="run-a", **kw)  # type: ignore[arg-type]
    other, _ = repo.ingest_recording("r1", b"upload", run_token="run-b", **kw)  # type: ignore[arg-type]
    untold, _ = repo.ingest_recording("r1", b"upload", **kw)  # type: ignore[arg-type]
    assert (first.created, retry.created, other.created, untold.created) == (True, True, False, False)
    assert first.recording_id == retry.recording_id == other.recording_id
