"""Planning in worker processes: each loads its method once, then plans the batches sent to it.

``w2m plan-many`` and the reconstruct flow plan on such workers (``pool="processes"``, or
``"auto"`` from :data:`PROCESS_MIN_BATCHES` batches on), so that the Python of two batches runs at once instead of taking turns on one GIL
(docs/benchmarks.md, throughput). The functions here run in the workers; they and their arguments
pickle. :func:`planning_pool` is the reconstruct flow's pool, one per process and method, kept for
the next run. Importing this module imports no torch.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from flows.batches import Pool, cpu_cores, keep_freed_memory, process_context
from w2m_core.errors import InvalidInputError, StorageError, W2MError
from w2m_core.types import FramedWalk, Method, Plan

PROCESS_MIN_BATCHES = 2
"""``pool="auto"`` plans on worker processes from this many batches on, on threads below: one batch
is planned on one worker either way, and a worker's start-up (import torch, load the models) does
not pay for itself there (docs/benchmarks.md, throughput)."""

POOL_CHOICES = ("auto", "threads", "processes")
"""What ``plan-many --pool`` and the reconstruct flow's ``pool`` accept."""


def choose_pool(pool: str, workers: int, n_batches: int) -> Pool:
    """Where ``n_batches`` batches are planned for ``pool`` (one of :data:`POOL_CHOICES`).

    ``auto``: on worker processes when there are at least two workers and
    :data:`PROCESS_MIN_BATCHES` batches, so that the Python of two batches runs at once; on threads
    of this process otherwise.
    """
    if pool not in POOL_CHOICES:
        raise InvalidInputError(f"pool={pool!r}; use threads, processes or auto")
    if pool == "processes" or (pool == "auto" and workers > 1 and n_batches >= PROCESS_MIN_BATCHES):
        return "processes"
    return "threads"


_WORKER_METHOD: list[Any] = []
"""In a worker process: its method and version, or the error that loading them raised."""


def start_worker(method: str, models: Path | None, threads: int) -> None:
    """Once in each worker process: load the method, set torch's intra-op threads to ``threads``.

    The method is :func:`flows.methods.select_method` of ``method`` and ``models``; a loading error is
    kept and raised by every batch. A worker plans and nothing else, so it keeps freed memory for
    the next batch (:func:`flows.batches.keep_freed_memory`).
    """
    from flows.methods import select_method

    keep_freed_memory()
    try:
        _WORKER_METHOD[:] = [select_method(method, models)]
    except W2MError as exc:
        _WORKER_METHOD[:] = [exc]
    if "torch" in sys.modules:
        import torch

        torch.set_num_threads(threads)


def worker_method() -> tuple[Method, str]:
    """The method and version this worker loaded (:func:`start_worker`); its loading error raised."""
    if not _WORKER_METHOD:
        raise InvalidInputError("this process is not a planning worker; start it with start_worker")
    chosen = _WORKER_METHOD[0]
    if isinstance(chosen, W2MError):
        raise chosen
    method: tuple[Method, str] = chosen
    return method


def plan_all(method: Method, version: str, rooms: Sequence[Sequence[FramedWalk]]) -> list[Plan | W2MError]:
    """Plans of a batch in one pass; when the batch fails, room by room so that one bad room is named."""
    from w2m_core.pipeline import plan_many

    try:
        return list(plan_many(rooms, method, version))
    except StorageError:
        raise
    except W2MError:
        out: list[Plan | W2MError] = []
        for walks in rooms:
            try:
                out.append(plan_many([walks], method, version)[0])
            except StorageError:
                raise
            except W2MError as exc:
                out.append(exc)
        return out


def plan_all_in_worker(rooms: Sequence[Sequence[FramedWalk]]) -> list[Plan | W2MError]:
    """:func:`plan_all` with this worker's method."""
    return plan_all(*worker_method(), rooms)


def planning_pool(method: str, model_dir: str, workers: int) -> ProcessPoolExecutor:
    """``workers`` planning processes with ``method`` of ``model_dir`` loaded, started once per process.

    The cores are shared among them (torch's threads: ``cores // workers`` each). The pool lives as
    long as this process, or until :func:`close_planning_pools`; one that broke (a worker killed) is
    replaced by the next call. One pool is kept: a call for another method, folder or number of
    workers ends the earlier pool's workers once they have planned what was sent to them, so that a
    long-lived process (a test session, a served flow) does not gather idle workers.
    """
    if workers < 1:
        raise InvalidInputError(f"workers={workers}; it must be at least 1")
    key = (method, model_dir, workers)
    with _LOCK:
        pool = _POOLS.get(key)
        if pool is None or getattr(pool, "_broken", False):
            for old in _POOLS.values():  # another key's pool, or this key's broken one
                old.shutdown(wait=False)  # its submitted batches still finish
            _POOLS.clear()
            threads = max(1, cpu_cores() // workers)
            pool = ProcessPoolExecutor(
                workers, process_context(), start_worker, (method, Path(model_dir), threads)
            )
            _POOLS[key] = pool
        return pool


def warm_planning_pool(method: str, model_dir: str, workers: int) -> None:
    """Start the workers of :func:`planning_pool` now, without waiting for them to load their models.

    Each worker loads its models while the caller goes on, e.g. with its database queries, instead
    of when the first batch is sent. In a process whose fork server has not started yet, this call
    waits for it to import torch (docs/benchmarks.md, throughput, fifth pass).
    """
    pool = planning_pool(method, model_dir, workers)
    for _ in range(workers):
        pool.submit(_ready)


def _ready() -> bool:
    """A task that only makes a worker start."""
    return True


def close_planning_pools() -> None:
    """End the worker processes of every :func:`planning_pool` (the next call starts new ones)."""
    with _LOCK:
        pools = list(_POOLS.values())
        _POOLS.clear()
    for pool in pools:
        pool.shutdown(wait=True, cancel_futures=True)


_POOLS: dict[tuple[str, str, int], ProcessPoolExecutor] = {}
_LOCK = threading.Lock()
