"""``w2m demo``: the main job end to end on generated rooms, with pictures.

Generates rooms (synthetic and real ILC footprints), simulates a walk through each, writes the walks as
CSV files into ``OUT/rooms/`` (plus one deliberately broken file, which is reported and skipped),
plans every room, writes ``OUT/plans/<room>.geojson`` and ``.png``, and prints the paper-style table
against the ground truth.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import Progress

from w2m_core.errors import W2MError
from w2m_core.grid import door_segments, features_to_grid, footprint_polygon, mask_to_polygons, walk_idm
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.params import GridParams
from w2m_core.pipeline import BASELINE_VERSION, Method, grid_to_plan, heuristic_method, plan_walks
from w2m_core.planfile import write_plan_geojson
from w2m_core.recordings import read_walk, write_walk_csv
from w2m_core.render import render_plan_png
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.synth.real_footprints import load_ilc_footprints
from w2m_core.types import GridTransform


def run_demo(
    out: Path,
    n_rooms: int,
    seed: int,
    console: Console,
    progress: Callable[[], Progress],
    method: tuple[Method, str] = (heuristic_method, BASELINE_VERSION),
) -> dict[str, Any]:
    """Run the demo into ``out`` with ``method`` (and its version); returns a summary."""
    rooms_dir, plans_dir, truth_dir = out / "rooms", out / "plans", out / "truth"
    for d in (rooms_dir, plans_dir, truth_dir):
        d.mkdir(parents=True, exist_ok=True)
    try:
        footprints = load_ilc_footprints()
    except W2MError:
        footprints = []
    grid = GridParams()
    samples = []
    for k in range(n_rooms):
        family = "real" if (k % 3 == 2 and footprints) else "complex"
        spec = SampleSpec(family=family, seed=seed)  # type: ignore[arg-type]
        samples.append(
            (f"room-{k:02d}-{family}", make_sample(k, spec, footprints if family == "real" else None))
        )
    for name, s in samples:
        d = rooms_dir / name
        d.mkdir(exist_ok=True)
        write_walk_csv(s.walks[0], d / "walk-1.csv")
        truth_plan = grid_to_plan(s.grid, GridTransform(), walk_idm(s.walks[0], grid), "ground-truth")
        write_plan_geojson(truth_plan, truth_dir / f"{name}.geojson")
    broken = rooms_dir / "room-99-broken"
    broken.mkdir(exist_ok=True)
    (broken / "walk-1.csv").write_text("t_s,x_m,y_m\n0.0,1.0,1.0\n1.0,oops,1.2\n")

    scores, failed = [], {}
    truths = dict(samples)
    with progress() as bar:
        entries = sorted(p for p in rooms_dir.iterdir() if p.is_dir())
        task = bar.add_task("planning rooms", total=len(entries))
        for room in entries:
            try:
                walks = [read_walk(p) for p in sorted(room.glob("*.csv"))]
                plan = plan_walks(walks, method[0], method[1])
                write_plan_geojson(plan, plans_dir / f"{room.name}.geojson")
                truth = truths[room.name].grid
                true_fp, true_doors = footprint_polygon(truth), door_segments(truth)
                true_furn = mask_to_polygons(truth.furniture, truth.cell_size_m)
                score = score_plan(plan, truth)
                scores.append(score)
                render_plan_png(
                    plans_dir / f"{room.name}.png",
                    idm=walk_idm(plan.walks_grid[0], grid),
                    plan_grid=plan.grid,
                    truth_grid=features_to_grid(true_fp, true_doors, true_furn, plan.transform),
                    walk_xy_grid_m=plan.walks_grid[0].xy_m,
                    title=f"{room.name} ({method[1]})",
                    confidence=plan.confidence,
                    scores_text=(
                        f"interior P {score.interior_p:.2f} R {score.interior_r:.2f}   "
                        f"doors P {score.door_p:.2f} R {score.door_r:.2f}   IoU {score.footprint_iou:.2f}"
                    ),
                )
            except W2MError as exc:
                failed[room.name] = str(exc)
            bar.advance(task)
    table = aggregate_scores(scores, method[1])
    console.print(f"planned {len(scores)} rooms into {plans_dir} (GeoJSON + PNG)")
    for name, why in failed.items():
        console.print(f"[yellow]skipped {name}[/]: {why}")
    console.print(table.to_markdown())
    mean_iou = float(np.mean([s.footprint_iou for s in scores])) if scores else float("nan")
    return {"planned": len(scores), "failed": failed, "footprint_iou": mean_iou}
