"""Door scores of the shipped cascade with and without endpoint doors (``endpoint_door_radius_m``).

Run: ``.venv/bin/python benchmarks/eval_endpoint_doors.py val data/complex 0 0.5 1.0`` (split, data set,
then the radii to try, metres; 0 is the paper's cascade). Scores the first 200 rooms of the split end
to end with the paper's metrics.
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from storage.datasets import iter_split
from storage.models import load_cascade
from w2m_core.cascade import CascadeParams, cascade_method
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_many


def main() -> None:
    torch.set_num_threads(2)
    split, data, radii = sys.argv[1], Path(sys.argv[2]), [float(x) for x in sys.argv[3:]]
    models = load_cascade()
    samples = list(iter_split(data, split, 200))  # type: ignore[arg-type]
    align = "bbox_centre" if "measured" in str(data) else "none"
    for r in radii:
        method = cascade_method(models, CascadeParams(endpoint_door_radius_m=r))
        plans = plan_many([[s.walks[0]] for s in samples], method, models.version)
        scores = [
            score_plan(p, s.grid, align=align)  # type: ignore[arg-type]
            for s, p in zip(samples, plans, strict=True)
        ]
        t = aggregate_scores(scores, f"radius {r}")
        print(
            f"radius {r} m: doors P {t.doors.precision:.3f} R {t.doors.recall:.3f} F1 {t.doors.f1:.3f}; "
            f"interior F1 {t.interior.f1:.3f}, furniture F1 {t.furniture.f1:.3f}"
        )


if __name__ == "__main__":
    main()
