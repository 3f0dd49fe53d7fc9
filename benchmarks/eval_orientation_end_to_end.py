"""The cascade end to end with and without its orientation search (``CascadeParams.orientation_search``).

Plans the first ``N`` test rooms of a data set (one walk each) with the cascade of ``MODELS`` twice,
the walks turned by their dominant orientation and by the search, and prints the wall time, interior
F1, footprint IoU, doors F1 and furniture F1 of each.

Usage::

    .venv/bin/python benchmarks/eval_orientation_end_to_end.py DATA [MODELS] [N]

Results in docs/benchmarks.md ("Cascade v2: the shipped models").
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import torch

from storage.datasets import iter_split
from storage.models import PAPER_MODEL_DIR, load_cascade
from w2m_core.cascade import CascadeParams, cascade_method
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_many


def main() -> None:
    """Print one line per setting."""
    torch.set_num_threads(1)
    models = load_cascade(Path(sys.argv[2]) if len(sys.argv) > 2 else PAPER_MODEL_DIR)
    samples = list(iter_split(Path(sys.argv[1]), "test", int(sys.argv[3]) if len(sys.argv) > 3 else 60))
    print("| orientation search | seconds | interior F1 | IoU | doors F1 | furniture F1 |")
    print("|---|---:|---:|---:|---:|---:|")
    for search in (False, True):
        t0 = time.perf_counter()
        method = cascade_method(models, CascadeParams(orientation_search=search))
        plans = plan_many([[s.walks[0]] for s in samples], method, models.version)
        t = aggregate_scores([score_plan(p, s.grid) for p, s in zip(plans, samples, strict=True)], "x")
        print(
            f"| {search} | {time.perf_counter() - t0:.1f} | {t.interior.f1:.3f} | {t.footprint_iou:.3f} | "
            f"{t.doors.f1:.3f} | {t.furniture.f1:.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
