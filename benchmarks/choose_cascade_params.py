"""Choose the cascade's decision thresholds and wall options on validation rooms only.

Rooms of the validation split of each ``--data`` set are prepared once (end to end: the walk is
aligned by the pipeline, the plan scored in the walk's frame) and planned by the cascade of
``--models`` under each setting of one parameter at a time, the others at their current choice
(coordinate ascent, one pass in the order below). Each parameter is chosen for the mean over the
sets of the element it decides:

- ``straighten_min_run_cells`` and ``snap_walls_to_ends_m`` (walls): footprint IoU + doors F1;
- ``door_threshold`` and ``endpoint_door_radius_m``: doors F1;
- ``furniture_walk_clearance_m`` and ``furniture_threshold``: furniture F1.

Usage::

    .venv/bin/python benchmarks/choose_cascade_params.py --data data/v2/complex data/v2/measured \\
        --n 300 --models w2m_core/weights/cascade-v2

Results in docs/benchmarks.md ("Cascade v2: thresholds chosen on validation").
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from storage.datasets import iter_split, read_manifest
from storage.models import load_cascade
from w2m_core.cascade import CascadeModels, CascadeParams, cascade_method
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_prepared, prepare_walk
from w2m_core.synth.dataset import Sample
from w2m_core.types import PreparedRoom

GRID: list[tuple[str, list[Any], tuple[str, ...]]] = [
    ("straighten_min_run_cells", [0, 2], ("iou", "doors")),
    ("snap_walls_to_ends_m", [0.0, 0.5], ("iou", "doors")),
    ("door_threshold", [0.2, 0.35, 0.5, 0.65, 0.8, 0.85, 0.9, 0.95], ("doors",)),
    ("endpoint_door_radius_m", [0.0, 0.5, 1.0, 1.5], ("doors",)),
    ("furniture_walk_clearance_m", [0.0, 0.1, 0.2, 0.3, 0.4], ("furniture",)),
    ("furniture_threshold", [0.05, 0.1, 0.2, 0.3, 0.4], ("furniture",)),
]


Set = tuple[list[Sample], list[PreparedRoom], Literal["none", "bbox_centre"]]
"""A validation set: its rooms, prepared, and how plans are aligned to the truth for scoring."""


def _scores(models: CascadeModels, params: CascadeParams, sets: list[Set]) -> dict[str, float]:
    """Mean over the sets of interior F1, IoU, doors F1 and furniture F1."""
    rows = []
    for samples, prepared, align in sets:
        plans = plan_prepared(prepared, cascade_method(models, params), models.version)
        scores = [score_plan(p, s.grid, align=align) for p, s in zip(plans, samples, strict=True)]
        t = aggregate_scores(scores, "v")
        rows.append([t.interior.f1, t.footprint_iou, t.doors.f1, t.furniture.f1])
    m = np.mean(rows, axis=0)
    return {"interior": float(m[0]), "iou": float(m[1]), "doors": float(m[2]), "furniture": float(m[3])}


def main() -> None:
    """Print one table row per setting tried and the chosen parameters."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, nargs="+", required=True)
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--models", type=Path, default=None)
    ap.add_argument(
        "--params", default=None, help="comma-separated parameters to sweep (default: all, in order)"
    )
    ap.add_argument(
        "--set", action="append", default=[], help="NAME=VALUE: a parameter fixed before the sweep"
    )
    ap.add_argument(
        "--values", action="append", default=[], help="NAME=V1,V2,...: the values tried for a parameter"
    )
    args = ap.parse_args()
    tried = {k: v.split(",") for k, v in (x.split("=") for x in args.values)}
    models = load_cascade() if args.models is None else load_cascade(args.models)
    sets: list[Set] = []
    for root in args.data:
        samples = list(iter_split(root, "val", args.n))
        # measured-like walks carry odometry errors: scored as the paper does, bounding boxes centred
        align: Literal["none", "bbox_centre"] = (
            "bbox_centre" if read_manifest(root)["spec"].get("noise") == "measured" else "none"
        )
        sets.append((samples, [prepare_walk(s.walks[0]) for s in samples], align))
        print(f"{root}: {len(samples)} validation rooms, scored with align={align}")
    print(f"\n{models.version}\n")
    print("| parameter | value | interior F1 | IoU | doors F1 | furniture F1 |")
    print("|---|---:|---:|---:|---:|---:|")
    params = CascadeParams()
    for fixed in args.set:
        name, value = fixed.split("=")
        params = replace(params, **{name: type(getattr(params, name))(value)})
    chosen_names = None if args.params is None else set(args.params.split(","))
    for name, values, targets in GRID:
        if chosen_names is not None and name not in chosen_names:
            continue
        best, best_value = -1.0, getattr(params, name)
        if name in tried:
            values = [type(getattr(params, name))(v) for v in tried[name]]
        for value in values:
            s = _scores(models, replace(params, **{name: value}), sets)
            print(
                f"| {name} | {value} | {s['interior']:.3f} | {s['iou']:.3f} | {s['doors']:.3f} | {s['furniture']:.3f} |",
                flush=True,
            )
            objective = sum(s[t] for t in targets)
            if objective > best + 1e-9:
                best, best_value = objective, value
        params = replace(params, **{name: best_value})
    chosen = {name: getattr(params, name) for name, _, _ in GRID}
    print(f"\nchosen: {chosen}")


if __name__ == "__main__":
    main()
