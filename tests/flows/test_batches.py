"""Batches on threads: order, bounded read-ahead, and the cores shared among the threads' networks."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest
import torch

from flows.batches import cpu_cores, map_batches, network_threads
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
    before = torch.get_num_threads()
    with network_threads(2) as each:
        assert each == max(1, cpu_cores() // 2)
        assert torch.get_num_threads() == each
    assert torch.get_num_threads() == before
