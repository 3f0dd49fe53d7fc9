"""Batches of rooms on a few threads of one process, with the cores split between them.

The cascade's networks release the GIL while they compute, so while one thread's batch is in a
network another thread's batch can be read, prepared or vectorised in Python. With the networks on
one core each (``torch.set_num_threads``), two threads keep both cores of a small machine busy:
measured in docs/benchmarks.md ("Throughput"), against one thread whose networks use both cores.
At most ``2 * workers`` batches are in flight, so memory does not grow with the number of rooms.
Importing this module imports no torch.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from typing import TypeVar

from w2m_core.errors import InvalidInputError

T = TypeVar("T")
R = TypeVar("R")

DEFAULT_WORKERS = 2
"""Planning threads by default: two keep a two-core machine busy (docs/benchmarks.md)."""


def cpu_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@contextmanager
def network_threads(workers: int) -> Iterator[int]:
    """Give each of ``workers`` planning threads an equal share of the cores for the networks.

    Sets torch's intra-op threads to ``max(1, cores // workers)`` for the block and restores them
    after; yields that number. Imports torch (the callers plan with it anyway).
    """
    import torch

    if workers < 1:
        raise InvalidInputError(f"workers={workers}; it must be at least 1")
    before = torch.get_num_threads()
    each = max(1, cpu_cores() // workers)
    torch.set_num_threads(each)
    try:
        yield each
    finally:
        torch.set_num_threads(before)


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
        return libc
    except (OSError, AttributeError):  # not glibc
        return None


_LIBC = _libc()


def map_batches(fn: Callable[[T], R], batches: Iterable[T], workers: int) -> Iterator[R]:
    """``fn`` of every batch on ``workers`` threads, results in the batches' order.

    At most ``2 * workers`` batches are submitted and not yet collected; ``batches`` is consumed as
    results are taken, so a generator of batches is never read ahead further than that. With one
    worker, ``fn`` runs on the calling thread. An exception of ``fn`` is raised when its batch's
    result is taken (``fn`` should catch what a bad room raises, to keep the batch going). Free
    memory is handed back after every batch (:func:`release_free_memory`).
    """
    if workers < 1:
        raise InvalidInputError(f"workers={workers}; it must be at least 1")
    if workers == 1:
        for batch in batches:
            yield fn(batch)
            release_free_memory()
        return
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="w2m-plan") as pool:
        pending: list[Future[R]] = []
        for batch in batches:
            pending.append(pool.submit(fn, batch))
            if len(pending) >= 2 * workers:
                yield pending.pop(0).result()
                release_free_memory()
        for fut in pending:
            yield fut.result()
