"""Batches on threads and worker processes: order, bounded read-ahead, start-up, errors, cores shared."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from collections.abc import Iterator

import pytest
import torch

from flows.batches import SWITCH_INTERVAL_S, cpu_cores, map_batches, network_threads, process_context
from w2m_core.errors import InvalidInputError


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_results_come_in_the_batches_order(workers: int) -> None:
    assert list(map_batches(lambda b: b * 10, range(9), workers)) == [k * 10 for k in range(9)]


def test_batches_are_read_at_most_twice_the_workers_ahead() -> None:
    taken: list[int] = []

    def source() -> Iterator[int]:
        for k in range(20):
            taken.append(k)
            yield k

    results = map_batches(lambda b: b, source(), workers=2)
    assert next(results) == 0
    # the first result is taken once four batches (2 x 2 workers) were submitted
    assert len(taken) == 4
    assert list(results) == list(range(1, 20))


def test_one_worker_runs_on_the_calling_thread_and_several_do_not() -> None:
    me = threading.get_ident()
    assert set(map_batches(lambda _: threading.get_ident(), range(3), 1)) == {me}
    assert me not in set(map_batches(lambda _: threading.get_ident(), range(6), 2))


def test_an_error_of_a_batch_is_raised_when_its_result_is_taken() -> None:
    def fn(b: int) -> int:
        if b == 2:
            raise ValueError("batch 2")
        return b

    results = map_batches(fn, range(5), workers=2)
    assert [next(results), next(results)] == [0, 1]
    with pytest.raises(ValueError, match="batch 2"):
        next(results)


def test_no_worker_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="workers=0"):
        list(map_batches(lambda b: b, range(3), 0))
    with pytest.raises(InvalidInputError, match="workers=0"), network_threads(0):
        pass


def test_network_threads_split_the_cores_and_are_restored() -> None:
    before, interval = torch.get_num_threads(), sys.getswitchinterval()
    with network_threads(2) as each:
        assert each == max(1, cpu_cores() // 2)
        assert torch.get_num_threads() == each
        assert sys.getswitchinterval() == pytest.approx(min(interval, SWITCH_INTERVAL_S))
    assert torch.get_num_threads() == before
    assert sys.getswitchinterval() == interval


_STARTED: list[int] = []


def _start(tag: int) -> None:
    _STARTED.append(tag)


def _where(batch: int) -> tuple[int, int, list[int]]:
    return batch * 10, os.getpid(), list(_STARTED)


def _fail_on_two(batch: int) -> int:
    if batch == 2:
        raise InvalidInputError("batch 2")
    return batch


def test_processes_give_the_results_in_order_each_worker_started_once_and_not_here() -> None:
    got = list(map_batches(_where, range(9), 2, "processes", _start, (7,)))
    assert [r for r, _, _ in got] == [k * 10 for k in range(9)]
    pids = {pid for _, pid, _ in got}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    assert all(started == [7] for _, _, started in got)  # the initializer ran once per worker
    assert _STARTED == []  # and not in this process


def test_a_batch_error_in_a_worker_process_is_raised_here_with_its_type() -> None:
    results = map_batches(_fail_on_two, range(5), 2, "processes")
    assert [next(results), next(results)] == [0, 1]
    with pytest.raises(InvalidInputError, match="batch 2"):
        next(results)


def test_threads_run_the_initializer_once_on_the_calling_thread() -> None:
    seen: list[int] = []
    assert list(
        map_batches(lambda b: b, range(4), 2, "threads", lambda: seen.append(threading.get_ident()))
    ) == [
        0,
        1,
        2,
        3,
    ]
    assert seen == [threading.get_ident()]


def test_an_unknown_pool_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="pool='gpu'"):
        list(map_batches(lambda b: b, range(3), 2, "gpu"))  # type: ignore[arg-type]


def test_workers_are_forked_only_from_a_process_without_torch() -> None:
    assert process_context().get_start_method() == "forkserver"  # torch is imported in this process
    probe = "from flows.batches import process_context; print(process_context().get_start_method())"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "fork"


def _die(batch: int) -> int:
    if batch == 1:
        os._exit(3)  # a worker killed mid-batch (out of memory, a signal)
    return batch


def test_a_worker_process_that_dies_breaks_the_pool_loudly() -> None:
    from concurrent.futures.process import BrokenProcessPool

    with pytest.raises(BrokenProcessPool):
        list(map_batches(_die, range(4), 2, "processes"))


_MAPPED_PROBE = """
import ctypes, sys
import numpy as np
from flows.batches import keep_freed_memory
class Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]
libc = ctypes.CDLL("libc.so.6")
libc.mallinfo2.restype = Info
kept = keep_freed_memory() if sys.argv[1] == "keep" else None
block = np.ones(40 << 17)  # 40 MiB
print(kept, libc.mallinfo2().hblkhd >> 20)
"""


def test_kept_memory_comes_from_the_heap_not_a_fresh_mapping() -> None:
    """A 40 MiB block: glibc maps it afresh (and unmaps it when freed) unless told to keep memory."""

    def mapped_mib(mode: str) -> tuple[str, int]:
        out = subprocess.run(
            [sys.executable, "-c", _MAPPED_PROBE, mode], capture_output=True, text=True, check=True
        )
        kept, n = out.stdout.split()
        return kept, int(n)

    _, default = mapped_mib("default")
    kept, keep = mapped_mib("keep")
    assert default >= 40 and kept == "True"
    assert keep <= default - 40
