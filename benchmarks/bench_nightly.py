"""Throughput of the nightly flow: recordings per minute ingested, rooms per minute re-planned.

Run: ``.venv/bin/python benchmarks/bench_nightly.py [--rooms 48] [--repeats 3]``.

One inbox of ``--rooms`` simulated rooms, three recordings each (a trajectory CSV, an Android sensor
log and a walk2map IMU table, the two phone recordings through pedestrian dead reckoning), is ingested
and reconstructed into a fresh SQLite database per run, with the reconstruct stage on (a) threads of
the flow's process (one worker thread), (b) a local Dask cluster of one worker process and (c) of two.
Ingest always runs on the flow's thread pool. Prints the median over ``--repeats`` runs of each stage's
throughput and the ratio of (c) to (b). All runs share one temporary local Prefect server.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def make_inbox(root: Path, n_rooms: int) -> int:
    from w2m_core.recordings import write_imu_table, write_walk_csv
    from w2m_core.synth.dataset import SampleSpec, make_sample_with_long_walks
    from w2m_core.synth.imu import ImuSimParams, simulate_imu, write_android_log

    n = 0
    spec = SampleSpec(family="complex", seed=31, walks_per_room=3)
    for k in range(n_rooms):
        s = make_sample_with_long_walks(k, spec, 20.0)
        d = root / f"room-{k:03d}"
        d.mkdir(parents=True)
        write_walk_csv(s.walks[0], d / "1.csv")
        p = ImuSimParams(start_unix_s=1.7e9 + 100 * k)
        write_android_log(simulate_imu(s.walks[1], np.random.default_rng([k, 1]), p), d / "2.txt.gz")
        write_imu_table(
            simulate_imu(s.walks[2], np.random.default_rng([k, 2]), p), d / "3.parquet", resample=True
        )
        n += 3
    return n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=48)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--batch", type=int, default=16)
    a = ap.parse_args()

    from prefect.testing.utilities import prefect_test_harness

    from flows.ingest import ingest
    from flows.reconstruct import reconstruct

    modes = [("threads", 1), ("dask", 1), ("dask", 2)]
    with tempfile.TemporaryDirectory() as tmp, prefect_test_harness(server_startup_timeout=120):
        inbox = Path(tmp) / "inbox"
        t0 = time.perf_counter()
        n_rec = make_inbox(inbox, a.rooms)
        print(f"inbox: {a.rooms} rooms, {n_rec} recordings, simulated in {time.perf_counter() - t0:.0f} s")
        results: dict[str, list[tuple[float, float]]] = {}
        for r in range(a.repeats):
            for executor, workers in modes:
                db = Path(tmp) / f"run-{r}-{executor}-{workers}"
                db.mkdir(parents=True)
                url, blobs = f"sqlite:///{db / 'w2m.db'}", str(db / "blobs")
                got = ingest(str(inbox), url, blobs)
                assert got.n_ingested + got.n_quarantined == n_rec and got.n_failed == 0, got
                done = reconstruct(url, blobs, batch_size=a.batch, executor=executor, n_workers=workers)  # type: ignore[arg-type]
                assert done.n_planned == done.n_rooms == a.rooms and done.n_failed == 0, done
                if r == 0 and executor == "threads":
                    print(
                        f"quarantined {got.n_quarantined} of {n_rec} (phone logs whose dead reckoning found no walk)"
                    )
                key = f"{executor} x{workers}"
                results.setdefault(key, []).append((60 * n_rec / got.seconds, 60 * a.rooms / done.seconds))
                print(
                    f"run {r + 1} {key}: ingest {got.seconds:.1f} s, reconstruct {done.seconds:.1f} s",
                    flush=True,
                )
    print()
    print("| reconstruct on | recordings/min ingested | rooms/min re-planned |")
    print("|---|---:|---:|")
    med = {}
    for key, rows in results.items():
        ing = statistics.median(x for x, _ in rows)
        rec = statistics.median(y for _, y in rows)
        med[key] = rec
        print(f"| {key} | {ing:.0f} | {rec:.0f} |")
    print(f"\ntwo Dask workers / one: {med['dask x2'] / med['dask x1']:.2f}x rooms/min")


if __name__ == "__main__":
    main()
