"""Data-set generation throughput: samples per second, median of several runs.

Run: ``.venv/bin/python benchmarks/bench_datagen.py [--n 400] [--repeats 3]``. It times
``storage.datasets.make_dataset`` with one worker (the baseline) and with two, in the same run, and
prints the median samples/s and the ratio. Results go to docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from storage.datasets import make_dataset
from w2m_core.synth.dataset import SampleSpec


def _time(n: int, workers: int, family: str) -> float:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        make_dataset(Path(d), SampleSpec(family=family, seed=123), n, workers=workers, shard_size=100)  # type: ignore[arg-type]
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--family", default="complex")
    a = ap.parse_args()
    rates = {}
    for workers in (1, 2):
        times = [_time(a.n, workers, a.family) for _ in range(a.repeats)]
        rates[workers] = a.n / statistics.median(times)
        print(
            f"{a.family}: {workers} worker(s): median {statistics.median(times):.2f} s for {a.n} samples "
            f"= {rates[workers]:.0f} samples/s (runs: {', '.join(f'{t:.2f}' for t in times)})"
        )
    print(
        f"speed-up with 2 workers: {rates[2] / rates[1]:.2f}x; "
        f"20 000 samples would take {20000 / rates[2] / 60:.1f} min with 2 workers"
    )


if __name__ == "__main__":
    main()
