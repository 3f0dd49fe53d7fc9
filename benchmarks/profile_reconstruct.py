"""Where the reconstruct flow's CPU goes: its own process, its planning workers, the Prefect server.

Ingests ``--rooms`` generated rooms (``bench_throughput.make_rooms``) into a fresh SQLite database
inside ``prefect_test_harness``, waits ``--settle`` seconds (the server records the ingest's task runs
for a while), then runs reconstruct once per ``--pools`` entry and repeat, each on a fresh copy of the
ingested database. For each run it prints the wall time and the CPU seconds of

- the flow's process (reading walks, storing plans, Prefect's task engine; with ``pool=threads`` the
  planning too),
- the planning workers (``pool=auto|processes``),
- the Prefect server,

each per room, and the share of the three. The ingest is timed too, with the Prefect server's CPU
during it and after it, until the server is idle. The first ``pool=auto|processes`` run also times the
start of the workers, the fork server included, in this fresh process. The Prefect server's CPU while
idle is printed first, so that its share can be told from its baseline.

Usage::

    .venv/bin/python benchmarks/profile_reconstruct.py --work /tmp/tp/bench --rooms 500 --repeats 3

Results: docs/benchmarks.md, "Throughput, fifth pass".
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _cpu_s(proc: object) -> float:
    times = proc.cpu_times()  # type: ignore[attr-defined]
    return float(times.user + times.system)


def main() -> None:
    """Print the CPU split of reconstruct runs."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", type=Path, default=Path("/tmp/w2m-profile-reconstruct"))
    ap.add_argument("--rooms", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pools", default="processes,threads", help="comma-separated reconstruct pools")
    ap.add_argument("--settle", type=float, default=15.0)
    a = ap.parse_args()
    os.environ.setdefault("PREFECT_LOGGING_LEVEL", "ERROR")

    import psutil
    from bench_throughput import make_rooms, subset, wait_for_idle_server
    from prefect.testing.utilities import prefect_test_harness

    from flows.common import forget_repositories
    from flows.ingest import ingest
    from flows.planning import close_planning_pools, planning_pool
    from flows.reconstruct import model_version, reconstruct
    from storage.models import DEFAULT_MODEL_DIR

    if not (a.work / "all").is_dir() or len(list((a.work / "all").iterdir())) < a.rooms:
        make_rooms(a.work / "all", a.rooms)
    rooms = subset(a.work / "all", a.work / f"recon-{a.rooms}", a.rooms)
    me = psutil.Process()
    seed = a.work / "profile-db-seed"
    rows: dict[str, list[tuple[float, float, float, float, int]]] = {}
    with prefect_test_harness(server_startup_timeout=120):
        (server,) = [p for p in me.children(recursive=True) if "uvicorn" in " ".join(p.cmdline())]
        shutil.rmtree(seed, ignore_errors=True)
        seed.mkdir(parents=True)
        c0, t0 = _cpu_s(server), time.perf_counter()
        got = ingest(str(rooms), f"sqlite:///{seed / 'w2m.db'}", str(seed / "blobs"))
        t1, c1 = time.perf_counter(), _cpu_s(server)
        waited, _ = wait_for_idle_server(0.0, 300.0)
        print(
            f"ingest of {got.n_ingested} walks: {t1 - t0:.1f} s; Prefect server CPU {c1 - c0:.1f} s during it, "
            f"{_cpu_s(server) - c1:.1f} s in the {waited:.0f} s after it until idle"
        )
        time.sleep(a.settle)
        c0 = _cpu_s(server)
        time.sleep(5.0)
        print(
            f"{got.n_ingested} walks ingested; Prefect server idle: {(_cpu_s(server) - c0) / 5:.3f} CPU s per s"
        )
        version = model_version()  # the models loaded here once, as a long-lived process has them
        started = False
        for _ in range(a.repeats):
            for pool in a.pools.split(","):
                forget_repositories()
                db = a.work / "profile-db"
                shutil.rmtree(db, ignore_errors=True)
                shutil.copytree(seed, db)
                url = f"sqlite:///{db / 'w2m.db'}"
                if pool != "threads" and not started:
                    t = time.perf_counter()
                    planning_pool("cascade", str(DEFAULT_MODEL_DIR), 2).submit(int, "1").result()
                    print(
                        f"planning workers started (fork server included) in {time.perf_counter() - t:.2f} s"
                    )
                    started = True
                close_planning_pools()  # every run starts its workers, as a fresh flow process does
                time.sleep(1.0)
                before = {p.pid: _cpu_s(p) for p in me.children(recursive=True)}
                r0 = resource.getrusage(resource.RUSAGE_SELF)
                done = reconstruct(url, str(db / "blobs"), batch_size=32, n_workers=2, pool=pool)  # type: ignore[arg-type]
                r1 = resource.getrusage(resource.RUSAGE_SELF)
                own = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
                srv = _cpu_s(server) - before.get(server.pid, 0.0)
                kids = [p for p in me.children(recursive=True) if p.pid != server.pid]
                workers = sum(_cpu_s(p) - before.get(p.pid, 0.0) for p in kids)
                close_planning_pools()
                assert done.n_failed == 0 and done.n_planned > 0, done.failed
                rows.setdefault(pool, []).append((done.seconds, own, workers, srv, done.n_planned))
                total = own + workers + srv
                print(
                    f"  pool {pool} ({done.executor}), model {version}: {done.n_planned} rooms in {done.seconds:.2f} s; "
                    f"CPU s flow process {own:.2f} ({own / total:.0%}), workers and their fork server {workers:.2f} "
                    f"({workers / total:.0%}), Prefect server {srv:.2f} ({srv / total:.0%})",
                    flush=True,
                )
    for pool, runs in rows.items():
        n = runs[0][4]
        med = [statistics.median(r[k] for r in runs) for k in range(4)]
        print(
            f"pool {pool}, medians of {len(runs)} on {n} rooms: {med[0]:.2f} s wall; CPU per room: flow process "
            f"{1000 * med[1] / n:.2f} ms, workers {1000 * med[2] / n:.2f} ms, Prefect server {1000 * med[3] / n:.2f} ms; "
            f"CPU used {(med[1] + med[2] + med[3]) / (med[0] * len(os.sched_getaffinity(0))):.0%} of the cores' time"
        )


if __name__ == "__main__":
    main()
