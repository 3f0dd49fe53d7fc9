"""``w2m plan-many``'s batch path in one process: ms per room, without start-up, for comparing checkouts.

Run: ``.venv/bin/python benchmarks/bench_plan_batches.py ROOMS_DIR [--rooms 400] [--workers 2]
[--repeats 3]``; with ``PYTHONPATH=<other checkout>`` it times that checkout's code on the same rooms
(alternate the two to compare them on a noisy machine).

The rooms (``ROOMS_DIR/<room>/walk.csv``, the first ``--rooms`` of them; ``bench_throughput.py --work
DIR`` makes them in ``DIR/all``) are read, planned with the shipped cascade and written as GeoJSON
exactly as ``plan-many`` does (its ``_plan_room_batch`` on ``flows.batches.map_batches``, batches of
32, torch's threads shared among the workers), into a temporary folder; a warm-up of two batches,
then ``--repeats`` timed passes over all the rooms. Prints the median and the fastest pass.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("rooms_dir", type=Path)
    ap.add_argument("--rooms", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()

    from flows.batches import map_batches, network_threads
    from flows.cli import _plan_room_batch
    from flows.methods import select_method

    rooms = [(d.name, [d / "walk.csv"]) for d in sorted(a.rooms_dir.iterdir())[: a.rooms]]
    batches = [rooms[k : k + 32] for k in range(0, len(rooms), 32)]
    with tempfile.TemporaryDirectory() as out, network_threads(a.workers):
        plan = functools.partial(_plan_room_batch, a.rooms_dir, Path(out), False, select_method("cascade"))
        list(map_batches(plan, batches[:2], a.workers))
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            list(map_batches(plan, batches, a.workers))
            times.append(time.perf_counter() - t0)
    ms = [1000 * t / len(rooms) for t in times]
    print(
        f"{len(rooms)} rooms, {a.workers} workers: {statistics.median(ms):.2f} ms/room median, "
        f"{min(ms):.2f} fastest ({', '.join(f'{m:.2f}' for m in ms)})"
    )


if __name__ == "__main__":
    main()
