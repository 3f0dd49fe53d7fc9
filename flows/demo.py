"""``w2m demo``: the main job end to end, on the embedded database, from a fresh clone.

1. Simulates a handful of rooms (synthetic and real ILC footprints), each walked three times: a
   trajectory CSV (as from another odometry), a phone recording in the Android sensor-log format
   (simulated IMU, through our pedestrian dead reckoning) and, for every other room, a walk2map IMU
   table (Parquet). One more phone log is deliberately broken (cut short).
2. Drops them into ``OUT/inbox/<room>/`` and runs the ``nightly`` Prefect flow (ingest, then
   reconstruct) on a temporary local Prefect server, into the database of ``W2M_DATABASE_URL`` and
   the blob store of ``W2M_BLOB_ROOT``; by default both live beside the demo's output, in
   ``OUT/data/`` (or in ``W2M_DATA_DIR`` where that is set), never in the user's global data folder.
3. Prints the run's summary, the stored plans, one analyst SQL query over them and the scores against
   the simulated ground truth, and draws every plan to ``OUT/plans/<room>.png``.

Everything is seeded: a second run finds every recording already ingested and stores no new version,
and names the files that are still quarantined.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shlex
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table
from sqlalchemy import text

from storage.settings import StorageSettings
from w2m_core.errors import W2MError
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.planfile import write_plan_geojson
from w2m_core.recordings import write_imu_table, write_walk_csv
from w2m_core.synth.dataset import SampleSpec, make_sample_with_long_walks
from w2m_core.synth.imu import ImuSimParams, simulate_imu, write_android_log
from w2m_core.synth.real_footprints import load_ilc_footprints
from w2m_core.types import FloorPlanGrid, Plan, RigidTransform
from w2m_core.vectorise import grid_to_plan

DATA_DIR_ENV = "W2M_DATA_DIR"

DEMO_QUERY = """SELECT room_key, version, ROUND(area_m2, 1) AS area_m2, n_doors,
       ROUND(furniture_area_m2, 1) AS furniture_m2, ROUND(mean_confidence, 2) AS confidence
FROM current_floor_plans
ORDER BY area_m2 DESC"""
"""The SQL the demo runs over the stored plans (the ``current_floor_plans`` analyst view)."""


def _rooms(n_rooms: int, seed: int) -> list[tuple[str, Any]]:
    try:
        footprints = load_ilc_footprints()
    except W2MError:
        footprints = []
    out = []
    for k in range(n_rooms):
        family = "real" if (k % 3 == 2 and footprints) else "complex"
        spec = SampleSpec(family=family, seed=seed, walks_per_room=3)  # type: ignore[arg-type]
        s = make_sample_with_long_walks(k, spec, 20.0, footprints if family == "real" else None)
        out.append((f"room-{k:02d}-{family}", s))
    return out


DEMO_SITE, DEMO_BUILDING = "Demo campus", "Building A"
DEMO_ANCHOR_LON_DEG, DEMO_ANCHOR_LAT_DEG = 8.5417, 47.3769
"""Where the demo's building stands (WGS84): its rooms are laid out eastwards from here."""


def demo_room_meta(k: int, n_rooms: int) -> dict[str, Any]:
    """The ``room.json`` of demo room ``k``: every room in one building.

    Each room lies 20 m east of the one before, north-up; the last room (of two or more) has no
    georeference, as a room mapped before its building was surveyed.
    """
    meta: dict[str, Any] = {"site": DEMO_SITE, "building": DEMO_BUILDING}
    if k < n_rooms - 1 or n_rooms == 1:
        metres_per_deg_lon = 111_320.0 * float(np.cos(np.radians(DEMO_ANCHOR_LAT_DEG)))
        meta |= {
            "anchor_lon_deg": round(DEMO_ANCHOR_LON_DEG + 20.0 * k / metres_per_deg_lon, 7),
            "anchor_lat_deg": DEMO_ANCHOR_LAT_DEG,
            "heading_deg": 0.0,
        }
    return meta


def write_inbox(
    inbox: Path, n_rooms: int, seed: int, advance: Callable[[], None]
) -> dict[str, FloorPlanGrid]:
    """Simulate the rooms and their recordings into ``inbox``; returns each room's true grid."""
    truths: dict[str, FloorPlanGrid] = {}
    rng = np.random.default_rng(seed)
    rooms = _rooms(n_rooms, seed)
    first_walk = rooms[0][1].walks[2]
    for k, (name, s) in enumerate(rooms):
        d = inbox / name
        d.mkdir(parents=True, exist_ok=True)
        truths[name] = s.grid
        write_walk_csv(s.walks[0], d / "1-trajectory.csv")
        params = ImuSimParams(rate_hz=float(rng.choice([50.0, 100.0])), start_unix_s=1.7e9 + 3600 * k)
        phone = simulate_imu(s.walks[1], np.random.default_rng([seed, k, 1]), params)
        if not (d / "2-phone.txt.gz").exists():
            write_android_log(phone, d / "2-phone.txt.gz")
        if k % 2 == 0 and not (d / "3-phone-imu.parquet").exists():
            other = simulate_imu(s.walks[2], np.random.default_rng([seed, k, 2]), params)
            write_imu_table(other, d / "3-phone-imu.parquet", resample=True)
        (d / "1-trajectory.csv.meta.json").write_text('{"contributor": "demo-odometry-app"}')
        (d / "room.json").write_text(json.dumps(demo_room_meta(k, n_rooms)))
        advance()
    # one phone log whose upload was cut off mid-line
    bad = inbox / "room-00-complex" / "4-phone-cut-off.txt"
    if not bad.exists():
        tmp = inbox / ".cut-off.txt"
        write_android_log(simulate_imu(first_walk, np.random.default_rng([seed, 99])), tmp)
        data = tmp.read_bytes()
        tmp.unlink()
        bad.write_bytes(
            data[: len(data) // 3].rsplit(b"\n", 1)[0] + b"\n1700000000123\tTYPE_ACCELEROMETER\t0.12\t"
        )
    return truths


def viewer_command(settings: StorageSettings) -> str:
    """The shell command that serves the viewer on the demo's database and blob store."""
    w2m = Path(sys.executable).with_name("w2m")
    env = f"W2M_DATABASE_URL={shlex.quote(settings.resolved_database_url())}"
    if settings.blob_root is not None:
        env += f" W2M_BLOB_ROOT={shlex.quote(str(settings.resolved_blob_root()))}"
    return f"{env} {shlex.quote(str(w2m) if w2m.exists() else 'w2m')} serve"


def walks_fused_text(plan: Plan, n_walks: int) -> str:
    """``fused / total`` walks of a plan: ``"2 / 3"`` when one of three walks was not fused."""
    fused = n_walks if plan.registration is None else int(plan.registration.fused.sum())
    return f"{fused} / {n_walks}"


def _f1(p: float, r: float) -> str:
    return f"{2 * p * r / (p + r):.2f}" if p + r > 0 else "-"


def run_demo(
    out: Path, n_rooms: int, seed: int, console: Console, progress: Callable[[], Progress]
) -> dict[str, Any]:
    """Run the demo into ``out``; returns a summary (counts, new versions, scores)."""
    inbox, plans_dir = out / "inbox", out / "plans"
    plans_dir.mkdir(parents=True, exist_ok=True)
    with demo_data_dir(out):
        return _run_demo(out, inbox, plans_dir, n_rooms, seed, console, progress)


@contextlib.contextmanager
def quiet_prefect() -> Iterator[None]:
    """Prefect's console log at errors only, while the demo's flow runs.

    The demo prints its own summary, quarantined files included. The level is put back afterwards, so a process that runs the demo keeps its own logging.
    """
    logger = logging.getLogger("prefect")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


@contextlib.contextmanager
def demo_data_dir(out: Path) -> Iterator[None]:
    """The demo's own data folder, ``OUT/data`` (database, blobs, contributor key), unless ``W2M_DATA_DIR`` is set.

    ``W2M_DATABASE_URL`` and ``W2M_BLOB_ROOT`` still win where set (the settings' usual order).
    """
    from storage.settings import get_settings

    if os.environ.get(DATA_DIR_ENV):
        yield
        return
    os.environ[DATA_DIR_ENV] = str(out.resolve() / "data")
    get_settings.cache_clear()
    try:
        yield
    finally:
        os.environ.pop(DATA_DIR_ENV, None)
        get_settings.cache_clear()


def _run_demo(
    out: Path,
    inbox: Path,
    plans_dir: Path,
    n_rooms: int,
    seed: int,
    console: Console,
    progress: Callable[[], Progress],
) -> dict[str, Any]:
    from flows.nightly import nightly
    from storage.exports import write_plan_png
    from storage.repository import Repository
    from storage.settings import get_settings

    settings = get_settings()
    console.print(
        f"database {settings.resolved_database_url()}\nblob store {settings.resolved_blob_root()}",
        markup=False,
        highlight=False,
    )
    with progress() as bar:
        task = bar.add_task("simulating rooms and phone recordings", total=n_rooms)
        truths = write_inbox(inbox, n_rooms, seed, lambda: bar.advance(task))

    with (
        quiet_prefect(),
        console.status("nightly flow: ingest, then reconstruct (starting a temporary Prefect server) ..."),
    ):
        summary = nightly(str(inbox))
    i, r = summary.ingest, summary.reconstruct
    console.print(
        f"ingest: {i.n_files} files, {i.n_ingested} ingested, {i.n_skipped} seen before, "
        f"{i.n_quarantined} quarantined ({i.seconds:.1f} s); reconstruct: {r.n_rooms} rooms changed, "
        f"{r.n_planned} new plan versions ({r.seconds:.1f} s)",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
    for url, why in i.quarantined.items():
        console.print(f"quarantined {url}: {why}", markup=False, highlight=False, soft_wrap=True)

    scores = []
    with Repository.open(settings) as repo:
        for q in repo.quarantined_recordings():  # files of an earlier run that are still bad
            if q.room_key in truths and q.error not in i.quarantined.values():
                console.print(
                    f"still quarantined (seen before, unchanged) in {q.room_key}: {q.error}",
                    markup=False,
                    highlight=False,
                    soft_wrap=True,
                )
        table = Table(title="stored plans (current versions)")
        for col in (
            "room",
            "version",
            "walks fused",
            "area m²",
            "doors",
            "furniture m²",
            "confidence",
            "interior F1",
            "doors F1",
        ):
            table.add_column(col, justify="left" if col == "room" else "right")
        with progress() as bar:
            task = bar.add_task("drawing plans", total=len(truths))
            for name, truth in truths.items():
                stored = repo.current_plan(name)
                bar.advance(task)
                if stored is None:
                    continue
                score = score_plan(stored.plan, truth)
                scores.append(score)
                s = stored.summary
                write_plan_png(
                    stored, repo.walks_of_room(name), plans_dir / f"{name}.png", room=repo.get_room(name)
                )
                n = truth.cells.shape[0]
                truth_plan = grid_to_plan(
                    truth, RigidTransform(), np.zeros((n, n), np.float32), "ground-truth"
                )
                write_plan_geojson(truth_plan, plans_dir / f"{name}.truth.geojson")
                table.add_row(
                    name,
                    str(s.version),
                    walks_fused_text(stored.plan, s.n_walks),
                    f"{s.area_m2:.1f}",
                    str(s.n_doors),
                    f"{s.furniture_area_m2:.1f}",
                    f"{s.mean_confidence:.2f}",
                    f"{_f1(score.interior_p, score.interior_r)}",
                    f"{_f1(score.door_p, score.door_r)}",
                )
        console.print(table)
        console.print(f"SQL over the analyst view:\n{DEMO_QUERY}", markup=False, highlight=False)
        with repo.engine.connect() as conn:
            result = conn.execute(text(DEMO_QUERY))
            sql = Table(*result.keys())
            for row in result:
                sql.add_row(*(str(v) for v in row))
        console.print(sql)
        counts = repo.counts()
    console.print(aggregate_scores(scores, "stored plans vs simulated ground truth").to_markdown())
    console.print(f"plans drawn to {plans_dir}/", markup=False, highlight=False)
    console.print(
        f"browse them in the viewer (http://127.0.0.1:8765): {viewer_command(settings)}",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
    return {
        "ingested": i.n_ingested,
        "skipped": i.n_skipped,
        "quarantined": dict(i.quarantined),
        "new_versions": dict(r.versions),
        "counts": counts,
        "planned": len(scores),
    }
