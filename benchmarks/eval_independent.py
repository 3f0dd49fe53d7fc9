"""Every method against the trivial rules on rooms and walks of the independent generator.

The rooms and walks come from :mod:`benchmarks.independent`, written from the paper and the contracts
alone (never imported by training: ``tests/test_layers.py`` checks that no package imports
``benchmarks``). For each variant the generator is run once, every method plans every walk end to
end (walk in, plan in the walk's frame out) and the plan is scored against the true plan with the
paper's metric (Sec. 7.1) and footprint IoU, for all rooms, per room family and per walk behaviour:

- ``true``: walks in the room frame, both ends at doors;
- ``off-door``: each walk end away from any door with probability 0.5 (``--off-door-prob 0.5``);
- ``odometry``: odometry-like walks (``--odometry``): the plan is taken back through the walk frame's
  known rotation, translation and scale, then its bounding box centred on the truth's, as the paper
  does for measured walks.

Usage::

    .venv/bin/python benchmarks/eval_independent.py --rooms 500 --seed 0 --work /tmp/ind \\
        [--variants true,off-door,odometry] [--methods cascade,heuristic,pix2pix,rule-box,rule-walk,rule-unvisited]

Prints Markdown tables; results in docs/benchmarks.md ("Cascade v2: the test bench").
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from shapely import affinity

from flows.methods import select_method
from w2m_core.metrics import aggregate_scores, score_plan_features
from w2m_core.pipeline import plan_many
from w2m_core.planfile import read_plan_geojson
from w2m_core.recordings import read_walk

VARIANTS = {"true": [], "off-door": ["--off-door-prob", "0.5"], "odometry": ["--odometry"]}
METHODS = ("cascade", "heuristic", "pix2pix", "rule-box", "rule-walk", "rule-unvisited")


def _generate(out: Path, rooms: int, seed: int, options: list[str]) -> None:
    if (out / "manifest.json").is_file():
        return
    cmd = [
        sys.executable,
        "-m",
        "benchmarks.independent",
        "--n",
        str(rooms),
        "--seed",
        str(seed),
        "--out",
        str(out),
    ]
    subprocess.run([*cmd, *options], check=True, capture_output=True)


def _back_to_room(geom: Any, props: dict[str, Any]) -> Any:
    """A plan geometry of an odometry-like walk taken back to the room frame (rotation, shift, scale)."""
    tx, ty = props["odometry_translation_m"]
    g = affinity.translate(geom, -tx, -ty)
    g = affinity.rotate(g, -float(props["odometry_rotation_deg"]), origin=(0.0, 0.0))
    s = 1.0 / float(props["odometry_scale"])
    return affinity.scale(g, s, s, origin=(0.0, 0.0))


def _table(title: str, groups: dict[str, dict[str, list[Any]]]) -> str:
    lines = [
        f"\n{title}\n",
        "| rooms | method | n | interior F1 | IoU | doors F1 | furniture F1 |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for group, by_method in sorted(groups.items(), key=lambda g: (g[0] != "all", g[0])):
        for method, scores in by_method.items():
            t = aggregate_scores(scores, method)
            furn = "n/a" if math.isnan(t.furniture.f1) else f"{t.furniture.f1:.3f}"
            doors = "n/a" if math.isnan(t.doors.f1) else f"{t.doors.f1:.3f}"
            lines.append(
                f"| {group} | {method} | {t.n_rooms} | {t.interior.f1:.3f} | {t.footprint_iou:.3f} | "
                f"{doors} | {furn} |"
            )
    return "\n".join(lines)


def main() -> None:
    """Generate, plan and score every variant; print the tables."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rooms", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--methods", default=",".join(METHODS))
    args = ap.parse_args()
    methods = {name: select_method(name) for name in args.methods.split(",")}
    for variant in args.variants.split(","):
        folder = args.work / variant
        t0 = time.perf_counter()
        _generate(folder, args.rooms, args.seed, VARIANTS[variant])
        names = sorted(p.stem for p in (folder / "walks").glob("*.csv"))
        walks = [read_walk(folder / "walks" / f"{n}.csv") for n in names]
        truths = [read_plan_geojson(folder / "truth" / f"{n}.geojson") for n in names]
        groups: dict[str, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
        for name, (method, version) in methods.items():
            for k in range(0, len(walks), 64):
                plans = plan_many([[w] for w in walks[k : k + 64]], method, version)
                for plan, truth in zip(plans, truths[k : k + 64], strict=True):
                    fp, doors, furn = plan.footprint, plan.doors, plan.furniture
                    if variant == "odometry":
                        fp, furn = _back_to_room(fp, truth.properties), _back_to_room(furn, truth.properties)
                        doors = tuple(_back_to_room(d, truth.properties) for d in doors)
                    score = score_plan_features(
                        fp,
                        doors,
                        furn,
                        truth.footprint,
                        truth.doors,
                        truth.furniture,
                        align="bbox_centre" if variant == "odometry" else "none",
                    )
                    props = truth.properties
                    for group in ("all", f"family {props['family']}", f"walk {props['behaviour']}"):
                        groups[group][name].append(score)
        dt = time.perf_counter() - t0
        print(_table(f"**{variant}** ({len(walks)} rooms, seed {args.seed}, {dt:.0f} s)", groups), flush=True)


if __name__ == "__main__":
    main()
