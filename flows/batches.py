"""Batches of rooms on a few threads or worker processes, with the cores split between them.

*Threads.* The cascade's networks release the GIL while they compute, so while one thread's batch
is in a network another thread's batch can be read, prepared or vectorised in Python. With the
networks on one core each (``torch.set_num_threads``), two threads keep both cores of a small
machine busy, but the Python of all threads still takes turns on one GIL.

*Processes.* Each worker process has its own interpreter and its own networks (loaded once, by the
pool's initializer), so the Python of two batches runs at once too; a worker costs its start-up
(importing torch, loading the models). Workers are forked when this process has one thread and
torch is not yet imported (they then share its imported modules), else started by a fork server
(:func:`process_context`).

Either way at most ``2 * workers`` batches are in flight, so memory does not grow with the number
of rooms; docs/benchmarks.md ("Throughput") has the measurements. Importing this module imports no
torch.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import contextmanager
from multiprocessing.context import BaseContext
from typing import Any, Literal, TypeVar

from w2m_core.errors import InvalidInputError

T = TypeVar("T")
R = TypeVar("R")

DEFAULT_WORKERS = 2
"""Planning workers by default: two keep a two-core machine busy (docs/benchmarks.md)."""

Pool = Literal["threads", "processes"]
"""Where :func:`map_batches` runs its batches."""


def cpu_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


SWITCH_INTERVAL_S = 0.0005
"""The interpreter's thread switch interval while threads plan (Python's default is 5 ms).

A thread whose network op has returned waits for the GIL until the thread holding it lets go, at
the latest after the switch interval, once per op; a shorter one keeps the networks fed while
another thread runs Python (the reconstruct flow on threads: docs/benchmarks.md, throughput)."""


@contextmanager
def network_threads(workers: int) -> Iterator[int]:
    """Give each of ``workers`` planning threads an equal share of the cores for the networks.

    Sets torch's intra-op threads to ``max(1, cores // workers)`` for the block, and the thread
    switch interval to at most :data:`SWITCH_INTERVAL_S`; restores both after; yields the number of
    threads. Imports torch (the callers plan with it anyway).
    """
    import torch

    if workers < 1:
        raise InvalidInputError(f"workers={workers}; it must be at least 1")
    before = torch.get_num_threads()
    each = max(1, cpu_cores() // workers)
    torch.set_num_threads(each)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(min(interval, SWITCH_INTERVAL_S))
    try:
        yield each
    finally:
        torch.set_num_threads(before)
        sys.setswitchinterval(interval)


M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
"""glibc's ``mallopt`` parameters (malloc.h)."""

REUSE_BLOCKS_BELOW_BYTES = 64 << 20
KEEP_FREE_TOP_BYTES = 256 << 20


def keep_freed_memory() -> bool:
    """Make glibc keep freed memory for reuse in this process, instead of handing it back at once.

    By default glibc serves a block of more than about 128 kB (a network's activations, a batch of
    maps) from a fresh mapping and unmaps it when freed, so every batch of rooms faults its pages in
    anew and the kernel zeroes them: a sixth of planning's CPU time (docs/benchmarks.md,
    throughput). Here blocks below ``REUSE_BLOCKS_BELOW_BYTES`` come from the heap and are reused,
    and the heap's free top is handed back only past ``KEEP_FREE_TOP_BYTES``. Memory stays bounded
    by the largest batch's working set. Returns False where the C library is not glibc (nothing
    changed).
    """
    if _LIBC is None:
        return False
    return bool(
        _LIBC.mallopt(M_MMAP_THRESHOLD, REUSE_BLOCKS_BELOW_BYTES) == 1
        and _LIBC.mallopt(M_TRIM_THRESHOLD, KEEP_FREE_TOP_BYTES) == 1
    )


def release_free_memory() -> None:
    """Hand the C heap's free pages back to the system (glibc ``malloc_trim``; elsewhere nothing).

    Planning allocates and frees arrays of many sizes on several threads; glibc keeps what is freed
    in per-thread arenas, so without this the resident size creeps up with the rooms planned
    (docs/benchmarks.md, "Throughput").
    """
    if _LIBC is not None:
        _LIBC.malloc_trim(0)


def _libc() -> ctypes.CDLL | None:
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
        return libc
    except (OSError, AttributeError):  # not glibc
        return None


_LIBC = _libc()


FORKSERVER_PRELOAD = ["torch", "flows.planning", "w2m_core.cascade", "w2m_core.pipeline"]
"""What the fork server imports once, so that the workers forked from it start with it imported."""


def process_context() -> BaseContext:
    """How worker processes start: forked, or from a fork server.

    Forked from this process while it has one thread and no torch; else from a fork server, since
    forking a process whose torch has run, or whose other threads may hold locks, would copy those
    locks held.
    """
    if "torch" not in sys.modules and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(FORKSERVER_PRELOAD)
    return ctx


def map_batches(
    fn: Callable[[T], R],
    batches: Iterable[T],
    workers: int,
    pool: Pool = "threads",
    initializer: Callable[..., object] | None = None,
    initargs: tuple[Any, ...] = (),
    keep_memory: bool = False,
) -> Iterator[R]:
    """``fn`` of every batch on ``workers`` threads or worker processes, results in the batches' order.

    At most ``2 * workers`` batches are submitted and not yet collected; ``batches`` is consumed as
    results are taken, so a generator of batches is never read ahead further than that. With one
    thread, ``fn`` runs on the calling thread. An exception of ``fn`` is raised when its batch's
    result is taken (``fn`` should catch what a bad room raises, to keep the batch going).

    Memory: by default free memory is handed back after every batch (:func:`release_free_memory`),
    in the process that planned it. ``keep_memory=True``: freed memory is kept for the next batches
    instead (:func:`keep_freed_memory`, in every planning process: this one for threads, each
    worker for processes), which is faster and bounded by the largest batch's working set.

    With ``pool="processes"``, ``fn``, the batches and the results cross processes, so they must
    pickle (a module-level function or a :func:`functools.partial` of one); ``initializer(*initargs)``
    runs once in each worker first (e.g. to load the models), and only there. With threads it is
    run once, on the calling thread.
    """
    if workers < 1:
        raise InvalidInputError(f"workers={workers}; it must be at least 1")
    if pool not in ("threads", "processes"):
        raise InvalidInputError(f"pool={pool!r}; use 'threads' or 'processes'")
    trim: Callable[[], None] = _keep if keep_memory else release_free_memory
    if pool == "threads":
        if keep_memory:
            keep_freed_memory()
        if initializer is not None:
            initializer(*initargs)
    if pool == "threads" and workers == 1:
        for batch in batches:
            yield fn(batch)
            trim()
        return
    executor: Executor
    if pool == "processes":
        start = (keep_memory, initializer, initargs)
        executor = ProcessPoolExecutor(workers, process_context(), _start_worker, start)
    else:
        executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="w2m-plan")
    with executor:
        pending: list[Future[R]] = []
        for batch in batches:
            work = (_trimmed, fn, batch) if pool == "processes" and not keep_memory else (fn, batch)
            pending.append(executor.submit(*work))
            if len(pending) >= 2 * workers:
                yield pending.pop(0).result()
                trim()
        for fut in pending:
            yield fut.result()


def _keep() -> None:
    """Nothing: freed memory stays for the next batch (:func:`keep_freed_memory`)."""


def _start_worker(
    keep_memory: bool, initializer: Callable[..., object] | None, initargs: tuple[Any, ...]
) -> None:
    """A worker process's start: the allocator set up as asked, then ``initializer(*initargs)``."""
    if keep_memory:
        keep_freed_memory()
    if initializer is not None:
        initializer(*initargs)


def _trimmed(fn: Callable[[T], R], batch: T) -> R:
    """``fn(batch)``, then the worker's free memory handed back."""
    try:
        return fn(batch)
    finally:
        release_free_memory()
