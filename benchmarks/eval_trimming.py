"""Does trimming the standing-still start and end help? Cascade and heuristic on measured-like walks.

Run: ``.venv/bin/python benchmarks/eval_trimming.py`` (the first 300 rooms of the ``data/measured``
test split, scored after aligning bounding-box centres; a walk too still to trim is kept as it is).
"""

from __future__ import annotations

from pathlib import Path

import torch

from storage.datasets import iter_split
from storage.models import load_cascade
from w2m_core.baseline import heuristic_method
from w2m_core.cascade import cascade_method
from w2m_core.errors import InvalidInputError
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_many
from w2m_core.recordings import trim_walk
from w2m_core.types import Walk


def _trimmed(w: Walk) -> Walk:
    try:
        return trim_walk(w)[0]
    except InvalidInputError:
        return w


def main() -> None:
    torch.set_num_threads(2)
    models = load_cascade()
    samples = list(iter_split(Path("data/measured"), "test", 300))
    methods = (
        ("cascade", cascade_method(models), models.version),
        ("heuristic", heuristic_method, "heuristic"),
    )
    for name, method, version in methods:
        for trim in (False, True):
            walks = [[_trimmed(s.walks[0]) if trim else s.walks[0]] for s in samples]
            plans = plan_many(walks, method, version)
            scores = [score_plan(p, s.grid, align="bbox_centre") for s, p in zip(samples, plans, strict=True)]
            t = aggregate_scores(scores, name)
            print(
                f"{name} {'trimmed' if trim else 'raw'}: interior F1 {t.interior.f1:.3f}, doors F1 "
                f"{t.doors.f1:.3f} (P {t.doors.precision:.3f} R {t.doors.recall:.3f}), furniture F1 {t.furniture.f1:.3f}"
            )


if __name__ == "__main__":
    main()
