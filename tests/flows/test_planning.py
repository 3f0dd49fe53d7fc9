"""Where batches are planned (``choose_pool``), and the one planning pool a process keeps."""

from __future__ import annotations

import pytest

from flows.planning import PROCESS_MIN_BATCHES, choose_pool, close_planning_pools, planning_pool
from w2m_core.errors import InvalidInputError


@pytest.mark.parametrize(
    ("pool", "workers", "n_batches", "expected"),
    [
        ("auto", 2, PROCESS_MIN_BATCHES, "processes"),
        ("auto", 2, PROCESS_MIN_BATCHES - 1, "threads"),
        ("auto", 1, 100, "threads"),
        ("threads", 2, 100, "threads"),
        ("processes", 1, 1, "processes"),
    ],
    ids=["auto-enough-batches", "auto-one-batch", "auto-one-worker", "threads", "processes"],
)
def test_choose_pool(pool: str, workers: int, n_batches: int, expected: str) -> None:
    assert choose_pool(pool, workers, n_batches) == expected


def test_an_unknown_pool_is_refused_naming_it() -> None:
    with pytest.raises(InvalidInputError, match=r"pool='gpu'; use threads, processes or auto"):
        choose_pool("gpu", 2, 4)


def test_a_process_keeps_one_planning_pool_the_earlier_one_ended() -> None:
    """Another method asks for another pool; the earlier pool's workers end, the same key reuses."""
    try:
        first = planning_pool("heuristic", "models-a", 1)
        assert planning_pool("heuristic", "models-a", 1) is first
        second = planning_pool("heuristic", "models-b", 1)
        assert second is not first
        with pytest.raises(RuntimeError, match="shutdown"):
            first.submit(int, "1")
        assert second.submit(int, "7").result(timeout=120) == 7
    finally:
        close_planning_pools()
