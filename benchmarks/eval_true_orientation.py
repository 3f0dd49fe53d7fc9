"""What the walk's orientation costs: the cascade with the estimated orientation against the true one.

The rooms of a data set are axis-aligned in the grid frame and their walks stored in it, so rotating a
walk by 0 gives it its room's true axes, while the pipeline rotates it by minus
:func:`w2m_core.grid.dominant_orientation_rad`. Scores both with the paper's metric (Sec. 7.1) on the
first ``--n`` test rooms, and the true orientation's gain per walk behaviour.

Usage::

    .venv/bin/python benchmarks/eval_true_orientation.py --data /tmp/v2/complex --n 500

Results in docs/benchmarks.md ("Cascade v2: the test bench").
"""

from __future__ import annotations

import argparse
from pathlib import Path

from flows.methods import select_method
from storage.datasets import iter_split
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_prepared, prepare_walk


def main() -> None:
    """Print the score rows of both orientations, for all rooms and per behaviour."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--align", default="none")
    args = ap.parse_args()
    method, version = select_method("cascade")
    samples = list(iter_split(args.data, "test", args.n))
    rows = []
    for label, rot in (("estimated", None), ("true", 0.0)):
        prepared = [prepare_walk(s.walks[0], rotation_rad=rot) for s in samples]
        plans = plan_prepared(prepared, method, version)
        scores = [score_plan(p, s.grid, align=args.align) for p, s in zip(plans, samples, strict=True)]
        for b in (None, "tour", "visits", "wander"):
            keep = [sc for sc, s in zip(scores, samples, strict=True) if b is None or s.behaviours[0] == b]
            t = aggregate_scores(keep, label)
            rows.append(
                f"| {label} | {b or 'all'} | {t.n_rooms} | {t.interior.f1:.3f} | {t.footprint_iou:.3f} | "
                f"{t.doors.f1:.3f} | {t.furniture.f1:.3f} |"
            )
    print("| orientation | walks | rooms | interior F1 | IoU | doors F1 | furniture F1 |")
    print("|---|---|---:|---:|---:|---:|---:|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
