"""Where the time of planning goes: the whole path, per stage, per room.

Run: ``.venv/bin/python benchmarks/profile_plan.py [--rooms 200] [--threads 1]``.

Generated rooms (one walk each, written as walk CSVs) go through what ``w2m plan-many`` does on one
thread: read the walk file, align and rasterise it, the cascade (walk channels, footprint U-Net,
graph cut, boundary loop, door graph, door GCN, door post-processing, furniture U-Net), vectorise,
write the GeoJSON; then what the reconstruct flow adds, the database reads and writes (a fresh
SQLite file). Each stage is the cumulative time, under ``cProfile``, of the functions that do it
(``STAGES`` below names them), divided by the rooms. Start-up (imports, model loading) is timed
apart, without the profiler, in fresh interpreters. ``--threads`` is torch's intra-op threads.

The profiler inflates the Python stages (every call is counted); use the table for proportions and
``benchmarks/bench_throughput.py`` for rates.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STAGES: list[tuple[str, str, str]] = [
    # (stage, file suffix, function): the largest cumulative time of a function of that name in that
    # file (the outermost, where a file has nested functions of one name, as the U-Net's blocks)
    ("read walk file", "odometry/_recording.py", "read_recording"),
    ("align + inverse-distance map", "pipeline.py", "prepare_walks"),
    ("walk channels", "nn/_inputs.py", "room_walk_maps"),
    ("U-Net forward (footprint + furniture)", "nn/_unet.py", "forward"),
    ("graph cut (footprint MRF)", "postprocess/_footprint.py", "regularise_footprint"),
    ("boundary loop", "grid/_boundary.py", "extract_boundary_loop"),
    ("door graphs", "nn/_door_graph.py", "build_door_graph"),
    ("door graph batching", "nn/_door_graph.py", "batch_door_graphs"),
    ("door GCN forward", "nn/_door_gcn.py", "forward"),
    ("door labels (endpoint rule, cleaning)", "postprocess/_doors.py", "clean_door_labels"),
    ("furniture input", "nn/_inputs.py", "furniture_input"),
    ("vectorise (grid to plan)", "w2m_core/vectorise.py", "grid_to_plan"),
    ("GeoJSON writing", "w2m_core/planfile.py", "write_plan_geojson"),
    ("database: walks read", "storage/repository/_recordings.py", "walks_of_room"),
    ("database: plan written", "storage/repository/_plans.py", "save_plan"),
]


def _make_rooms(root: Path, n: int) -> list[Path]:
    from w2m_core.recordings import write_walk_csv
    from w2m_core.synth.dataset import SampleSpec, make_sample

    paths = []
    for k in range(n):
        p = root / f"room-{k:04d}.csv"
        write_walk_csv(make_sample(k, SampleSpec(family="complex", seed=99)).walks[0], p)
        paths.append(p)
    return paths


def _startup(repeats: int) -> dict[str, float]:
    """Median wall seconds of fresh interpreters doing only the imports and model loading."""
    snippets = {
        "python -c 'import torch'": "import torch",
        "imports of w2m plan": "import flows.cli, storage.models, w2m_core.odometry, w2m_core.planfile",
        "imports + load the shipped models": (
            "import flows.cli, w2m_core.odometry, w2m_core.planfile\n"
            "from flows.methods import select_method\nselect_method('cascade')"
        ),
    }
    out: dict[str, list[float]] = {k: [] for k in snippets}
    for _ in range(repeats):
        for name, code in snippets.items():
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True)
            out[name].append(time.perf_counter() - t0)
    return {k: sorted(v)[len(v) // 2] for k, v in out.items()}


def _cumulative(stats: pstats.Stats, suffix: str, func: str) -> float:
    times = [
        row[3]
        for (filename, _, name), row in stats.stats.items()  # type: ignore[attr-defined]
        if name == func and filename.replace("\\", "/").endswith(suffix)
    ]
    return max(times, default=0.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=200)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3, help="start-up runs (median)")
    a = ap.parse_args()

    import torch

    torch.set_num_threads(a.threads)
    from flows.methods import select_method
    from flows.reconstruct import PARAM_HASH
    from storage.repository import Repository
    from storage.settings import StorageSettings
    from w2m_core.errors import W2MError
    from w2m_core.odometry import read_recording
    from w2m_core.pipeline import plan_prepared, prepare_walks
    from w2m_core.planfile import write_plan_geojson

    method, version = select_method("cascade")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        paths = _make_rooms(root, a.rooms)
        (root / "out").mkdir()
        repo = Repository.open(
            StorageSettings(database_url=f"sqlite:///{root / 'w2m.sqlite'}", blob_root=root / "blobs")
        )
        for p in paths:  # the walks in the database, as ingest leaves them
            try:
                rec = read_recording(p)
            except W2MError:
                continue
            repo.ensure_room(p.stem)
            repo.ingest_recording(p.stem, p.read_bytes(), format="csv", contributor="bench", walk=rec.walk)
        for p in paths[:8]:  # warm-up, outside the profile
            with contextlib.suppress(W2MError):
                plan_prepared([prepare_walks([read_recording(p).framed_walk])], method, version)
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        n_planned = 0
        for k in range(0, len(paths), 32):
            ready = []
            for p in paths[k : k + 32]:
                try:
                    rec = read_recording(p)
                    ready.append((p, prepare_walks([rec.framed_walk])))
                except W2MError:
                    continue
            plans = plan_prepared([r[1] for r in ready], method, version)
            for (p, _), plan in zip(ready, plans, strict=True):
                write_plan_geojson(plan, root / "out" / f"{p.stem}.geojson")
                stored = repo.walks_of_room(p.stem)
                repo.save_plan(p.stem, plan, walk_ids=[w.walk_id for w in stored], param_hash=PARAM_HASH)
                n_planned += 1
        prof.disable()
        wall = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    print(
        f"{n_planned} of {a.rooms} rooms planned, torch threads {a.threads}, {wall:.2f} s under the profiler"
    )
    print(f"{'stage':<42} {'ms/room':>8} {'share':>6}")
    for stage, suffix, func in STAGES:
        t = _cumulative(stats, suffix, func)
        print(f"{stage:<42} {1000 * t / n_planned:8.2f} {t / wall:6.1%}")
    print(f"{'total (profiled)':<42} {1000 * wall / n_planned:8.2f}")
    print("start-up, fresh interpreters, median wall s:")
    for name, s in _startup(a.repeats).items():
        print(f"  {name:<40} {s:.2f}")


if __name__ == "__main__":
    main()
