"""Throughput of planning with the shipped models: each figure beside what it is compared with.

Run: ``.venv/bin/python benchmarks/bench_throughput.py [--repeats 3] [--skip-reconstruct] [--parts
plan-many,plan-one,rss,reconstruct]`` (``--parts``: only those of the four below; all by default).

Generated rooms (one walk CSV each, ``ROOMS/<room>/walk.csv``, complex family, seed 99) are made once;
then, in one run:

1. ``w2m plan-many`` on ``--many`` and on ``--few`` rooms (fresh processes, interleaved, median of
   ``--repeats``), both on worker processes (``--pool processes``, what ``--pool auto`` chooses for
   ``--many`` rooms), so that the difference leaves out the workers' start-up as it leaves out the
   command's: the marginal rate ``(many - few) / (t_many - t_few)`` and its per-room time; beside it
   the same with ``--pool auto`` (which plans ``--few`` rooms, one batch, on threads); all
   beside the per-room forward time of the shipped networks alone on the same rooms' inputs
   (measured after each repeat, median; recorded from one planning pass, then replayed: footprint
   U-Net, door GCN, furniture U-Net, batches of 32) both on one thread of torch with two cores (torch's threads = 2) and on two
   threads with one core each, as plan-many runs them; the faster is the yardstick.
2. ``w2m plan`` of one room beside ``python -c "import torch"`` (fresh processes, interleaved,
   median of ``2 * repeats + 1``).
3. Peak RSS of ``w2m plan-many`` on ``--rss-small`` and ``--rss-large`` rooms, on threads and on
   worker processes: the summed proportional RSS (PSS) of the command and its workers, sampled
   every 20 ms, and the
   largest single process's ``ru_maxrss`` (read by a parent that runs nothing else).
4. The reconstruct flow on ``--reconstruct`` changed rooms (ingested first into a fresh database),
   on the threads executor as it runs by default (``pool="auto"``: planning on worker processes
   from two batches on, each run starting its own) and with ``pool="threads"`` (planning on the
   flow's threads), on SQLite and, when ``W2M_TEST_POSTGRES_URL`` names a server, PostgreSQL, run
   ``--reconstruct-repeats`` times each (median): rooms/min beside ``w2m plan-many`` on the same rooms
   in the same run (``--few`` rooms, then all of them, for the marginal rate: ``--repeats`` such pairs
   first, then one just before each reconstruct run, all pooled into medians). Each run is also
   compared with the pair just before it, so that both sides of that ratio share the machine's hour.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Literal

_SCRIPT = Path(sys.executable).with_name("w2m")
W2M = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-c", "from flows.cli import main; main()"]
"""The ``w2m`` command as a user runs it (the venv's console script)."""


def make_rooms(root: Path, n: int, start: int = 0) -> Path:
    """``root/<room>/walk.csv`` for rooms ``start .. start + n - 1`` of one generator stream."""
    from w2m_core.recordings import write_walk_csv
    from w2m_core.synth.dataset import SampleSpec, make_sample

    root.mkdir(parents=True, exist_ok=True)
    spec = SampleSpec(family="complex", seed=99)
    for k in range(start, start + n):
        d = root / f"room-{k:05d}"
        if not (d / "walk.csv").exists():
            d.mkdir(exist_ok=True)
            write_walk_csv(make_sample(k, spec).walks[0], d / "walk.csv")
    return root


def subset(src: Path, dst: Path, n: int) -> Path:
    """A folder of copies of the first ``n`` rooms of ``src`` (copies: the inbox reader skips links)."""
    dst.mkdir(parents=True, exist_ok=True)
    for d in sorted(src.iterdir())[:n]:
        if not (dst / d.name).exists():
            shutil.copytree(d, dst / d.name)
    return dst


CHILD_USAGE: dict[str, list[tuple[float, float, int]]] = {}
"""Per command label: (user s, system s, minor page faults) of each timed run, from ``RUSAGE_CHILDREN``."""


def timed(cmd: list[str], label: str = "") -> float:
    """Wall seconds of ``cmd``; with ``label``, its CPU time and page faults recorded in CHILD_USAGE."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if label:
        usage = (
            after.ru_utime - before.ru_utime,
            after.ru_stime - before.ru_stime,
            after.ru_minflt - before.ru_minflt,
        )
        CHILD_USAGE.setdefault(label, []).append(usage)
    return wall


def _marginal_usage(many: str, few: str, n: int) -> str:
    """Median user and system CPU ms and minor faults per room between the ``many`` and ``few`` runs."""
    med = [
        statistics.median(u[k] for u in CHILD_USAGE[many]) - statistics.median(u[k] for u in CHILD_USAGE[few])
        for k in range(3)
    ]
    return f"CPU per marginal room: user {1000 * med[0] / n:.2f} ms, system {1000 * med[1] / n:.2f} ms, {med[2] / n:.0f} minor page faults"


def _tree_rss_kb(pid: int) -> int:
    """Proportional resident kB (PSS: a page shared by k processes counts 1/k in each) of process
    ``pid`` and all its descendants now (Linux ``/proc``), so that forked workers' shared pages count once."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/smaps_rollup") as fh:
                total += next((int(line.split()[1]) for line in fh if line.startswith("Pss:")), 0)
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as fh:
                    todo.extend(int(c) for c in fh.read().split())
        except (FileNotFoundError, ProcessLookupError, StopIteration):
            continue
    return total


def peak_tree_rss_mb(cmd: list[str], every_s: float = 0.02) -> float:
    """Peak over time of the summed PSS of ``cmd`` and its worker processes, MB, sampled every ``every_s``."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    peak = 0
    while proc.poll() is None:
        peak = max(peak, _tree_rss_kb(proc.pid))
        time.sleep(every_s)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, cmd)
    return peak / 1024


def peak_rss_mb(cmd: list[str]) -> float:
    """Peak RSS of ``cmd``, MB: a fresh parent runs it and reads its children's ``ru_maxrss``."""
    probe = (
        "import resource, subprocess, sys; "
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    out = subprocess.run([sys.executable, "-c", probe, *cmd], check=True, capture_output=True, text=True)
    return int(out.stdout.split()[-1]) / 1024


def _forward_child(rooms: str, n: int) -> None:
    """Per-room forward time of the shipped networks alone (ms), printed as JSON."""
    import threading

    import torch

    from storage.models import DEFAULT_MODEL_DIR, load_cascade
    from w2m_core.cascade import cascade_method
    from w2m_core.errors import W2MError
    from w2m_core.odometry import read_recording
    from w2m_core.pipeline import plan_prepared, prepare_walks

    models = load_cascade(DEFAULT_MODEL_DIR).eval()
    nets = {"footprint": models.footprint, "doors": models.doors, "furniture": models.furniture}
    seen: dict[str, list[tuple[object, ...]]] = {k: [] for k in nets}
    hooks = [
        net.register_forward_pre_hook(lambda _m, args, k=k: seen[k].append(args)) for k, net in nets.items()
    ]
    prepared = []
    for d in sorted(Path(rooms).iterdir())[:n]:
        try:
            prepared.append(prepare_walks([read_recording(d / "walk.csv").framed_walk]))
        except W2MError:
            continue
    plan_prepared(prepared, cascade_method(models), models.version)  # records every network's inputs
    for h in hooks:
        h.remove()
    n_rooms = len(prepared)
    batches = list(zip(seen["footprint"], seen["doors"], seen["furniture"], strict=True))

    def run(part: list[tuple[tuple[object, ...], ...]]) -> None:
        with torch.inference_mode():
            for fp, dr, fu in part:
                models.footprint(*fp)
                models.doors(*dr)
                models.furniture(*fu)

    out = {}
    for name, threads, workers in (
        ("one thread, torch on 2 cores", 2, 1),
        ("two threads, 1 core each", 1, 2),
    ):
        torch.set_num_threads(threads)
        run(batches[:1])  # warm-up
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            if workers == 1:
                run(batches)
            else:
                parts = [batches[k::workers] for k in range(workers)]
                ts = [threading.Thread(target=run, args=(p,)) for p in parts]
                for t in ts:
                    t.start()
                for t in ts:
                    t.join()
            times.append(time.perf_counter() - t0)
        out[name] = 1000 * statistics.median(times) / n_rooms
    print(json.dumps({"rooms": n_rooms, "ms_per_room": out}))


def _plan_many(rooms: Path, out: Path, pool: str = "auto") -> list[str]:
    return [*W2M, "plan-many", str(rooms), "--out", str(out), "--pool", pool]


def bench_plan_many(root: Path, a: argparse.Namespace) -> float:
    many = subset(root / "all", root / f"many-{a.many}", a.many)
    few = subset(root / "all", root / f"few-{a.few}", a.few)
    t_many, t_few, t_many_auto, t_few_auto = [], [], [], []
    forward: dict[str, list[float]] = {}
    for _ in range(a.repeats):
        t_few.append(timed(_plan_many(few, root / "out-few", "processes"), "few"))
        t_many.append(timed(_plan_many(many, root / "out-many", "processes"), "many"))
        t_few_auto.append(timed(_plan_many(few, root / "out-few")))
        t_many_auto.append(timed(_plan_many(many, root / "out-many")))
        # the networks alone between the timed commands, so that the machine's hour is shared
        fwd = subprocess.run(
            [sys.executable, __file__, "--forward-child", str(many), str(a.many)],
            check=True,
            capture_output=True,
            text=True,
        )
        for name, ms in json.loads(fwd.stdout.strip().splitlines()[-1])["ms_per_room"].items():
            forward.setdefault(name, []).append(ms)
    dm, df = statistics.median(t_many), statistics.median(t_few)
    dma, dfa = statistics.median(t_many_auto), statistics.median(t_few_auto)
    rate = (a.many - a.few) / (dm - df)
    res = {"ms_per_room": {name: statistics.median(ms) for name, ms in forward.items()}}
    per_room = 1000 / rate
    print(
        f"plan-many --pool processes: {a.few} rooms {df:.2f} s, {a.many} rooms {dm:.2f} s (medians of {a.repeats})"
    )
    print(f"  marginal {rate:.1f} rooms/s = {per_room:.2f} ms/room (bar: >= 60 rooms/s)")
    print(f"  {_marginal_usage('many', 'few', a.many - a.few)}")
    auto = (a.many - a.few) / (dma - dfa)
    print(
        f"plan-many --pool auto: {a.few} rooms {dfa:.2f} s, {a.many} rooms {dma:.2f} s: marginal {auto:.1f} rooms/s"
    )
    for name, ms in res["ms_per_room"].items():
        print(
            f"  networks alone, {name}: {ms:.2f} ms/room (median of {a.repeats}, one run after each repeat) "
            f"-> plan-many / networks {per_room / ms:.2f}x"
        )
    best = min(res["ms_per_room"].values())
    print(f"  per-room time / fastest networks-alone time: {per_room / best:.2f}x (bar: <= 2)")
    return rate


def bench_plan_one(root: Path, a: argparse.Namespace) -> None:
    one = next((root / "all").iterdir()) / "walk.csv"
    t_plan, t_torch = [], []
    for _ in range(2 * a.repeats + 1):
        t_torch.append(timed([sys.executable, "-c", "import torch"]))
        t_plan.append(timed([*W2M, "plan", str(one), "--out", str(root / "one.geojson")]))
    p, t = statistics.median(t_plan), statistics.median(t_torch)
    print(f"w2m plan of one room {p:.2f} s, python -c 'import torch' {t:.2f} s: {p / t:.2f}x (bar: <= 1.5)")


def bench_rss(root: Path, a: argparse.Namespace) -> None:
    small = subset(root / "all", root / f"rss-{a.rss_small}", a.rss_small)
    large = subset(root / "all", root / f"rss-{a.rss_large}", a.rss_large)
    for pool in ("threads", "processes"):
        rs = peak_rss_mb(_plan_many(small, root / "out-rss-small", pool))
        rl = peak_rss_mb(_plan_many(large, root / "out-rss-large", pool))
        ts = peak_tree_rss_mb(_plan_many(small, root / "out-rss-small", pool))
        tl = peak_tree_rss_mb(_plan_many(large, root / "out-rss-large", pool))
        print(
            f"peak RSS of plan-many --pool {pool}: {a.rss_small} rooms {ts:.0f} MB, {a.rss_large} rooms "
            f"{tl:.0f} MB, all its processes together: {tl / ts:.2f}x (bar: <= 1.2); its largest process "
            f"{rs:.0f} MB and {rl:.0f} MB: {rl / rs:.2f}x"
        )


def bench_reconstruct(root: Path, a: argparse.Namespace) -> None:
    from prefect.testing.utilities import prefect_test_harness

    from flows.common import forget_repositories
    from flows.ingest import ingest
    from flows.planning import close_planning_pools
    from flows.reconstruct import reconstruct

    rooms = subset(root / "all", root / f"recon-{a.reconstruct}", a.reconstruct)
    few = subset(root / "all", root / f"few-{a.few}", a.few)
    t_pm, t_few = [], []

    def plan_many_pair() -> float:
        """One timing of ``few`` then all the rooms; the marginal rate of the pair, rooms/min."""
        t_few.append(timed(_plan_many(few, root / "out-few", "processes")))
        t_pm.append(timed(_plan_many(rooms, root / "out-recon", "processes")))
        return 60 * (a.reconstruct - a.few) / (t_pm[-1] - t_few[-1])

    for _ in range(a.repeats):
        plan_many_pair()
    backends = [("sqlite", None)]
    pg = os.environ.get("W2M_TEST_POSTGRES_URL")
    if pg:
        backends.append(("postgresql", pg))
    runs: dict[tuple[str, str], list[float]] = {(e, name): [] for e in POOLS for name, _ in backends}
    paired: dict[tuple[str, str], list[float]] = {key: [] for key in runs}
    with prefect_test_harness(server_startup_timeout=120):
        for _ in range(a.reconstruct_repeats):
            for pool in POOLS:
                for name, url in backends:
                    forget_repositories()  # each run on a fresh database, through a fresh engine
                    db = root / f"db-{name}"
                    shutil.rmtree(db, ignore_errors=True)
                    db.mkdir()
                    if url is None:
                        url = f"sqlite:///{db / 'w2m.db'}"
                    else:
                        _reset_postgres(url)
                    close_planning_pools()  # every run starts its planning workers, as a fresh process does
                    pair_rate = plan_many_pair()  # plan-many just before, in the same hour
                    got = ingest(str(rooms), url, str(db / "blobs"))
                    # the local Prefect server records the ingest's task runs (one per room) for a
                    # while after it returns; reconstruct is timed once it is done (docs/benchmarks.md)
                    waited, busy = wait_for_idle_server(a.settle, a.settle_max)
                    print(f"  server idle after {waited:.0f} s ({busy:.2f} CPU s/s before)", flush=True)
                    done = reconstruct(url, str(db / "blobs"), batch_size=32, n_workers=2, pool=pool)
                    assert done.n_failed == 0, done.failed
                    runs[pool, name].append(60 * done.n_rooms / done.seconds)
                    paired[pool, name].append(runs[pool, name][-1] / pair_rate)
                    print(
                        f"  reconstruct, pool {pool} ({done.executor}), {name}: {done.n_rooms} changed rooms ({got.n_ingested} walks) "
                        f"in {done.seconds:.1f} s",
                        flush=True,
                    )
    close_planning_pools()
    pm_rate = 60 * (a.reconstruct - a.few) / (statistics.median(t_pm) - statistics.median(t_few))
    pm_whole = 60 * a.reconstruct / statistics.median(t_pm)
    print(
        f"plan-many --pool processes of the same {a.reconstruct} rooms: {pm_rate:.0f} rooms/min marginal, "
        f"{pm_whole:.0f} whole command (medians of {len(t_pm)}: {a.repeats} first, then one before each "
        "reconstruct run)"
    )
    for (kind, name), rates in runs.items():
        rate = statistics.median(rates)
        print(
            f"reconstruct, threads executor, pool {kind}, {name}: {rate:.0f} rooms/min (median of {len(rates)}: "
            f"{', '.join(f'{r:.0f}' for r in rates)}): {rate / pm_rate:.2f}x marginal / {rate / pm_whole:.2f}x "
            f"whole command; each run against the plan-many pair just before it: median "
            f"{statistics.median(paired[kind, name]):.2f}x ({', '.join(f'{r:.2f}' for r in paired[kind, name])}) "
            "(bar: >= 0.7)"
        )


POOLS: tuple[Literal["auto", "threads"], ...] = ("auto", "threads")
"""Where the reconstruct flow's threads executor plans, timed: as by default (worker processes for
these rooms), and on its threads."""


IDLE_SERVER_CPU_PER_S = 0.1
"""The Prefect server counts as idle below this CPU use (s per s; it idles near 0.03)."""


def wait_for_idle_server(min_s: float, max_s: float) -> tuple[float, float]:
    """Wait ``min_s``, then until the local Prefect server (this process's uvicorn child) is idle.

    Idle: below :data:`IDLE_SERVER_CPU_PER_S` for two seconds running, or ``max_s`` in all. Returns
    the seconds waited and the server's CPU use in the first second after ``min_s``.
    """
    import psutil

    me = psutil.Process()
    (server,) = [p for p in me.children(recursive=True) if "uvicorn" in " ".join(p.cmdline())]
    t0 = time.monotonic()
    time.sleep(min_s)
    first, quiet = -1.0, 0
    while quiet < 2 and time.monotonic() - t0 < max_s:
        c0 = sum(server.cpu_times()[:2])
        time.sleep(1.0)
        rate = sum(server.cpu_times()[:2]) - c0
        first = rate if first < 0 else first
        quiet = quiet + 1 if rate < IDLE_SERVER_CPU_PER_S else 0
    return time.monotonic() - t0, first


def _reset_postgres(url: str) -> None:
    from sqlalchemy import create_engine, text

    engine = create_engine(url.replace("postgresql://", "postgresql+psycopg://", 1))
    with engine.begin() as c:
        c.execute(text("DROP SCHEMA public CASCADE; CREATE SCHEMA public"))
        c.execute(text("CREATE EXTENSION IF NOT EXISTS postgis"))
    engine.dispose()


PARTS = {
    "plan-many": bench_plan_many,
    "plan-one": bench_plan_one,
    "rss": bench_rss,
    "reconstruct": bench_reconstruct,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--many", type=int, default=400)
    ap.add_argument("--few", type=int, default=32)
    ap.add_argument("--rss-small", type=int, default=200)
    ap.add_argument("--rss-large", type=int, default=2000)
    ap.add_argument("--reconstruct", type=int, default=500)
    ap.add_argument("--reconstruct-repeats", type=int, default=3, help="reconstruct runs per backend")
    ap.add_argument("--skip-reconstruct", action="store_true")
    ap.add_argument("--settle", type=float, default=20.0, help="s at least between ingest and reconstruct")
    ap.add_argument(
        "--settle-max", type=float, default=180.0, help="s at most, waiting for the Prefect server to be idle"
    )
    ap.add_argument("--work", default="", help="keep the generated rooms here between runs")
    ap.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated, of {', '.join(PARTS)}")
    ap.add_argument("--forward-child", nargs=2)
    a = ap.parse_args()
    parts = {v for v in a.parts.split(",") if v}
    if not parts <= set(PARTS):
        ap.error(f"--parts {a.parts}: use some of {', '.join(PARTS)}")
    if a.skip_reconstruct:
        parts.discard("reconstruct")
    if a.forward_child:
        _forward_child(a.forward_child[0], int(a.forward_child[1]))
        return
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(a.work) if a.work else Path(tmp)
        t0 = time.perf_counter()
        needed = {"plan-many": a.many, "plan-one": 1, "rss": a.rss_large, "reconstruct": a.reconstruct}
        make_rooms(root / "all", max(needed[p] for p in parts) if parts else 1)
        print(f"rooms ready in {time.perf_counter() - t0:.0f} s; load at start: {os.getloadavg()[0]:.2f}")
        for part in PARTS:
            if part in parts:
                PARTS[part](root, a)
        print(f"load at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
