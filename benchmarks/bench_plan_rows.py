"""What planning one walk costs by its number of samples: the basis of ``ReadLimits.max_rows``.

A walk of ``n`` samples (a loop round a 5 m x 4 m room, walked again and again at 1.2 m/s, sampled
evenly) is planned with the shipped cascade (``w2m_core.pipeline.plan_walks``); median of ``--repeats``.

    python benchmarks/bench_plan_rows.py --rows 2000 20000 200000 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from flows.methods import select_method
from w2m_core.pipeline import plan_walks
from w2m_core.types import Walk


def loop_walk(n: int) -> Walk:
    """``n`` samples going round a 5 m x 4 m rectangle at 1.2 m/s (0.1 s apart)."""
    s = (np.arange(n) * 0.12) % 18.0  # arc length along the 18 m perimeter
    x = np.select([s < 5, s < 9, s < 14], [s, 5.0, 14.0 - s], 0.0)
    y = np.select([s < 5, s < 9, s < 14], [0.0, s - 5.0, 4.0], 18.0 - s)
    return Walk(np.arange(n) * 0.1, np.c_[x + 5.0, y + 5.0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, nargs="+", default=[20_000, 200_000])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    method, version = select_method("cascade")
    plan_walks([loop_walk(1000)], method, version)  # warm: models loaded, first call paid
    for n in args.rows:
        walk = loop_walk(n)
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            plan_walks([walk], method, version)
            times.append(time.perf_counter() - t0)
        print(f"{n:>9} samples: median {statistics.median(times):7.2f} s over {args.repeats} ({version})")


if __name__ == "__main__":
    main()
