"""Walls onto the walk's ends, and doors through them: the cascade's post-processing options swept.

Runs the shipped cascade with ``CascadeParams(snap_walls_to_ends_m=S, endpoint_door_radius_m=R)`` for
each ``S:R`` of ``--configs`` on the first ``--n`` rooms of a split, and prints the paper's metric
(Sec. 7.1) and footprint IoU. Choose on the validation split; report on the test splits once.

Usage::

    .venv/bin/python benchmarks/eval_wall_snapping.py --data /tmp/v2/complex --split val --n 500 \\
        --configs 0:0,0:1,0.5:0.5,0.75:0.5,0.75:1

Results in docs/benchmarks.md ("Cascade v2: walls onto the walk's ends").
"""

from __future__ import annotations

import argparse
from pathlib import Path

from storage.datasets import iter_split
from storage.models import load_cascade
from w2m_core.cascade import CascadeParams, cascade_method
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_many


def main() -> None:
    """Print one row per configuration."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--align", default="none")
    ap.add_argument("--configs", default="0:0,0:1,0.75:1")
    args = ap.parse_args()
    models = load_cascade()
    samples = list(iter_split(args.data, args.split, args.n))
    print(f"{args.data} [{args.split}], {len(samples)} rooms, align {args.align}\n")
    print("| snap_walls_to_ends_m | endpoint_door_radius_m | interior F1 | IoU | doors F1 | furniture F1 |")
    print("|---:|---:|---:|---:|---:|---:|")
    for config in args.configs.split(","):
        snap, radius = (float(v) for v in config.split(":"))
        method = cascade_method(
            models, CascadeParams(snap_walls_to_ends_m=snap, endpoint_door_radius_m=radius)
        )
        plans = plan_many([[s.walks[0]] for s in samples], method, models.version)
        t = aggregate_scores(
            [score_plan(p, s.grid, align=args.align) for p, s in zip(plans, samples, strict=True)], config
        )
        print(
            f"| {snap} | {radius} | {t.interior.f1:.3f} | {t.footprint_iou:.3f} | {t.doors.f1:.3f} | {t.furniture.f1:.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
