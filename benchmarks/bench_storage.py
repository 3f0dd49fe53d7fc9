"""Storage benchmark: write N floor plans with their grids, then time bounding-box queries.

Usage::

    python benchmarks/bench_storage.py --n 100000 --backend both \
        --postgres-url postgresql+psycopg://postgres@127.0.0.1:5432/postgres

For each backend it makes a fresh database (a SQLite file in a temporary folder; a new PostgreSQL
database, dropped afterwards unless --keep), bulk-loads N georeferenced rooms with one recording and
one walk each, then stores one plan per room through ``Repository.save_plan`` (or, with ``--batch N``,
``Repository.save_plans`` of N rooms at a time, one transaction each) (64 x 64 grid, labels and
four float32 probability arrays, doors, furniture, WGS84 geometry) and reports plans per second.
Then it times ``current_plans_in_bbox`` on random 300 m boxes (PostGIS: GiST + ``&&``; SQLite: the
bounding-box columns), median and p95 in milliseconds.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from scipy import ndimage
from shapely.geometry import LineString, MultiPolygon, box
from sqlalchemy import Engine, insert, text

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from storage.blobs import LocalBlobStore
from storage.engine import make_engine, normalise_url
from storage.migrate import upgrade
from storage.records import PlanToSave
from storage.repository import Repository
from storage.schema import RecordingRow, RoomRow, WalkRow
from w2m_core.grid import make_grid
from w2m_core.types import Cell, CellConfidence, Plan, RigidTransform

N_CELLS = 64
LON0, LAT0 = 8.5417, 47.3769  # a 20 km x 20 km city around this point
CITY_DEG = (0.26, 0.18)


def _templates(k: int, seed: int) -> list[Plan]:
    rng = np.random.default_rng(seed)
    out = []
    for t in range(k):
        w, h = int(rng.integers(12, 40)), int(rng.integers(12, 40))
        cells = np.zeros((N_CELLS, N_CELLS), dtype=np.uint8)
        cells[4 : 4 + h, 4 : 4 + w] = Cell.IN
        cells[6:9, 6:10] = Cell.FURN
        grid = make_grid(cells, cell_size_m=0.25)
        logits = ndimage.gaussian_filter(rng.normal(0, 4, (4, N_CELLS + 1, N_CELLS + 1)), (0, 2, 2))
        p = (1 / (1 + np.exp(-(logits + 6 * (np.pad(cells, ((0, 1), (0, 1))) > 0) - 3)))).astype(np.float32)
        conf = CellConfidence(p[0, :-1, :-1], p[1, :-1, :-1], p[2, :, :-1], p[3, :-1, :])
        wm, hm = w * 0.25, h * 0.25
        doors = (LineString([(1.0, 1.0), (1.9, 1.0)]), LineString([(1.0 + wm, 2.0), (1.0 + wm, 2.9)]))
        out.append(
            Plan(
                footprint=box(1.0, 1.0, 1.0 + wm, 1.0 + hm),
                doors=doors,
                furniture=MultiPolygon([box(1.5, 1.5, 2.5, 2.25)]),
                footprint_confidence=0.9,
                door_confidences=(0.8, 0.7),
                furniture_confidences=(0.6,),
                grid=grid,
                transform=RigidTransform(0.0, (0.0, 0.0), (0.0, 0.0)),
                model_version=f"bench-{t % 3}",
                n_walks=1,
                confidence=conf,
            )
        )
    return out


def _bulk_rooms(repo: Repository, n: int, seed: int) -> list[int]:
    """n georeferenced rooms, each with one recording and one walk (Core bulk inserts)."""
    rng = np.random.default_rng(seed)
    lon = LON0 + (rng.random(n) - 0.5) * CITY_DEG[0]
    lat = LAT0 + (rng.random(n) - 0.5) * CITY_DEG[1]
    t = np.linspace(0, 10, 50)
    xy = np.c_[np.cos(t), np.sin(t)] * 2 + 3
    walk = {"t_s": t, "xy_m": xy, "n_samples": 50, "length_m": 12.0, "duration_s": 10.0, "odometry": {}}
    batch = 5000
    with repo.engine.begin() as c:
        for s in range(0, n, batch):
            idx = range(s, min(n, s + batch))
            c.execute(
                insert(RoomRow),
                [
                    {
                        "id": i + 1,
                        "room_key": f"room-{i:06d}",
                        "anchor_lon_deg": float(lon[i]),
                        "anchor_lat_deg": float(lat[i]),
                        "heading_deg": float(i % 360),
                        "needs_replan": False,
                    }
                    for i in idx
                ],
            )
            c.execute(
                insert(RecordingRow),
                [
                    {
                        "id": i + 1,
                        "sha256": f"{i:064x}",
                        "room_id": i + 1,
                        "format": "csv",
                        "size_bytes": 1,
                        "contributor_id": "bench",
                        "status": "accepted",
                    }
                    for i in idx
                ],
            )
            c.execute(
                insert(WalkRow),
                [
                    {"id": i + 1, "recording_id": i + 1, "room_id": i + 1, "walk_index": 0, **walk}
                    for i in idx
                ],
            )
    return list(range(1, n + 1))


def run(
    backend: str,
    url: str,
    n: int,
    n_queries: int,
    seed: int,
    blobs: Path,
    writers: int = 1,
    batch: int = 1,
) -> dict[str, float]:
    engine = make_engine(url, pool_size=max(5, writers + 2))
    upgrade(engine)
    repo = Repository(engine, LocalBlobStore(blobs), b"bench-contributor-key-000000")
    t0 = time.perf_counter()
    walk_ids = _bulk_rooms(repo, n, seed)
    setup_s = time.perf_counter() - t0
    plans = _templates(64, seed)
    t0 = time.perf_counter()
    done = [0]
    lock = threading.Lock()

    def write(chunk: range) -> None:
        rooms = list(chunk)
        for k in range(0, len(rooms), batch):
            part = rooms[k : k + batch]
            if batch == 1:
                i = part[0]
                repo.save_plan(
                    f"room-{i:06d}", plans[i % len(plans)], walk_ids=[walk_ids[i]], param_hash="bench"
                )
            else:
                jobs = [PlanToSave(f"room-{i:06d}", plans[i % len(plans)], [walk_ids[i]]) for i in part]
                repo.save_plans(jobs, param_hash="bench")
            with lock:
                done[0] += len(part)
                if done[0] % 10000 < len(part):
                    rate = done[0] / (time.perf_counter() - t0)
                    print(f"  [{backend}] {done[0]} plans, {rate:.0f} plans/s so far", flush=True)

    chunks = [range(k, n, writers) for k in range(writers)]
    with ThreadPoolExecutor(writers) as pool:
        list(pool.map(write, chunks))
    write_s = time.perf_counter() - t0
    if backend == "postgres":
        with engine.connect() as c:
            c.execute(text("ANALYZE"))
            c.commit()
    rng = np.random.default_rng(seed + 1)
    half = (0.002, 0.00135)  # ~300 m x 300 m
    lat_ms, hits = [], []
    for _ in range(n_queries):
        lo = LON0 + (rng.random() - 0.5) * CITY_DEG[0]
        la = LAT0 + (rng.random() - 0.5) * CITY_DEG[1]
        q0 = time.perf_counter()
        res = repo.current_plans_in_bbox(lo - half[0], la - half[1], lo + half[0], la + half[1])
        lat_ms.append((time.perf_counter() - q0) * 1000)
        hits.append(len(res))
    with engine.connect() as c:
        size = c.execute(
            text(
                "SELECT sum(length(cells) + length(seg_h) + length(seg_v) + length(interior_prob) + length(furniture_prob) + length(door_prob_h) + length(door_prob_v)) FROM confidence_grids"
            )
        ).scalar()
    engine.dispose()
    lat_ms.sort()
    return {
        "n": n,
        "setup_s": setup_s,
        "write_s": write_s,
        "plans_per_s": n / write_s,
        "bbox_median_ms": statistics.median(lat_ms),
        "bbox_p95_ms": lat_ms[int(0.95 * (len(lat_ms) - 1))],
        "bbox_mean_hits": float(np.mean(hits)),
        "grid_bytes_per_plan": float(size or 0) / n,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10000, help="plans (rooms) to store")
    ap.add_argument("--backend", choices=["sqlite", "postgres", "both"], default="sqlite")
    ap.add_argument(
        "--postgres-url",
        default=os.environ.get("W2M_TEST_POSTGRES_URL"),
        help="admin URL of a PostgreSQL + PostGIS server (default: $W2M_TEST_POSTGRES_URL)",
    )
    ap.add_argument("--queries", type=int, default=200, help="bounding-box queries to time")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--writers", type=int, default=1, help="concurrent writer threads (PostgreSQL)")
    ap.add_argument("--keep", action="store_true", help="keep the databases")
    ap.add_argument("--batch", type=int, default=1, help="plans per save_plans call (1: save_plan)")
    args = ap.parse_args()
    backends = ["sqlite", "postgres"] if args.backend == "both" else [args.backend]
    for b in backends:
        with tempfile.TemporaryDirectory(prefix="w2m-bench-") as tmp:
            drop = None
            if b == "sqlite":
                url = f"sqlite:///{tmp}/bench.db"
            else:
                if not args.postgres_url:
                    sys.exit("--postgres-url (or W2M_TEST_POSTGRES_URL) is needed for the PostgreSQL run")
                admin = normalise_url(args.postgres_url)
                name = f"w2m_bench_{uuid.uuid4().hex[:8]}"
                adm = make_engine(admin, isolation_level="AUTOCOMMIT")
                with adm.connect() as c:
                    c.execute(text(f'CREATE DATABASE "{name}"'))
                url = admin.set(database=name).render_as_string(hide_password=False)

                def drop(name: str = name, adm: Engine = adm) -> None:
                    with adm.connect() as c:
                        c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
                    adm.dispose()

            try:
                r = run(
                    b,
                    url,
                    args.n,
                    args.queries,
                    args.seed,
                    Path(tmp) / "blobs",
                    args.writers if b == "postgres" else 1,
                    args.batch,
                )
            finally:
                if drop is not None and not args.keep:
                    drop()
            print(
                f"{b} ({args.writers if b == 'postgres' else 1} writer(s), batches of {args.batch}): {r['n']} plans in {r['write_s']:.1f} s = {r['plans_per_s']:.0f} plans/s "
                f"(setup {r['setup_s']:.1f} s); bbox query of current plans: median {r['bbox_median_ms']:.2f} ms, "
                f"p95 {r['bbox_p95_ms']:.2f} ms, {r['bbox_mean_hits']:.1f} hits on average; "
                f"grids {r['grid_bytes_per_plan'] / 1024:.1f} KiB per plan",
                flush=True,
            )


if __name__ == "__main__":
    main()
