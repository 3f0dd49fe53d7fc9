"""Reconstruct on Dask (a two-worker LocalCluster) or on planning processes gives the plans of threads."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from flows.ingest import ingest
from flows.reconstruct import reconstruct
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox

pytestmark = [pytest.mark.usefixtures("prefect_api"), pytest.mark.slow]


def _plans(url: str, blobs: Path) -> dict[str, tuple[str, int, tuple[str, ...], int]]:
    with Repository.open(StorageSettings(database_url=url, blob_root=blobs)) as repo:
        out = {}
        for s in repo.current_plans():
            p = repo.current_plan(s.room_key)
            assert p is not None
            out[s.room_key] = (
                p.plan.footprint.wkt,
                len(p.plan.doors),
                tuple(sorted(d.wkt for d in p.plan.doors)),
                s.version,
            )
        return out


def test_dask_local_cluster_matches_single_process(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 1 + k % 2 for k in range(6)})
    one = f"sqlite:///{tmp_path / 'one.db'}"
    drop = None
    if os.environ.get("W2M_TEST_POSTGRES_URL") or os.environ.get("W2M_REQUIRE_POSTGRES") == "1":
        from tests.storage.helpers import create_pg_database

        two, drop = create_pg_database("w2m_dask")  # the shared database of a Dask deployment
    else:
        two = f"sqlite:///{tmp_path / 'two.db'}"
    try:
        for url, blobs in ((one, tmp_path / "b1"), (two, tmp_path / "b2")):
            assert ingest(str(inbox), url, str(blobs)).n_ingested == 9
        a = reconstruct(one, str(tmp_path / "b1"), batch_size=2)
        b = reconstruct(two, str(tmp_path / "b2"), batch_size=2, executor="dask", n_workers=2)
        assert a.n_planned == b.n_planned == 6 and b.executor == "dask"
        assert _plans(one, tmp_path / "b1") == _plans(two, tmp_path / "b2")
    finally:
        if drop is not None:
            drop()


@pytest.mark.parametrize(
    "how",
    [{"executor": "processes"}, {"pool": "processes"}, {}],
    ids=["processes-executor", "processes-pool", "auto"],
)
def test_planning_processes_give_the_plans_of_threads(
    tmp_path: Path, w2m_env: Path, how: dict[str, str]
) -> None:
    """Planning on worker processes (by name, or ``pool="auto"`` for three batches), stored here;
    the plans of planning on threads."""
    from flows.planning import close_planning_pools

    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 1 + k % 2 for k in range(6)})
    one, two = f"sqlite:///{tmp_path / 'one.db'}", f"sqlite:///{tmp_path / 'two.db'}"
    for url, blobs in ((one, tmp_path / "b1"), (two, tmp_path / "b2")):
        assert ingest(str(inbox), url, str(blobs)).n_ingested == 9
    try:
        a = reconstruct(one, str(tmp_path / "b1"), batch_size=2, pool="threads")
        b = reconstruct(two, str(tmp_path / "b2"), batch_size=2, n_workers=2, **how)  # type: ignore[arg-type]
    finally:
        close_planning_pools()
    assert a.executor == "threads" and b.executor == "threads, planning on 2 processes"
    assert a.n_planned == b.n_planned == 6 and b.n_failed == 0
    assert _plans(one, tmp_path / "b1") == _plans(two, tmp_path / "b2")


def test_one_batch_is_planned_on_threads_by_default(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 1 for k in range(3)})
    url = f"sqlite:///{tmp_path / 'one.db'}"
    assert ingest(str(inbox), url, str(tmp_path / "b")).n_ingested == 3
    done = reconstruct(url, str(tmp_path / "b"), batch_size=16)
    assert done.n_planned == 3 and done.executor == "threads"
