"""What does the walk's axis estimate cost? One-walk plans aligned by it and by the room's true axes.

Usage::

    .venv/bin/python benchmarks/eval_alignment.py [--rooms 300] [--seed 0]

The first ``--rooms`` test rooms of the ``complex`` family (seed 0: the shipped ``data/complex`` rooms),
one simulated walk each, in the room's own axis-aligned frame. Printed: how far
:func:`w2m_core.grid.dominant_orientation_rad` is from the room's axes (degrees modulo 90), and the
shipped cascade's F1 per element and footprint IoU (paper's metrics) when the walk is aligned by that
estimate (what ``w2m plan`` does) and when it is aligned by the true axes (rotation 0, an oracle).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from storage.models import load_cascade
from w2m_core.cascade import cascade_method
from w2m_core.grid import dominant_orientation_rad
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import plan_prepared, prepare_walk
from w2m_core.synth.dataset import SampleSpec, make_sample, split_of


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rooms", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.set_num_threads(2)
    indices = [k for k in range(10 * a.rooms + 10) if split_of(k) == "test"][: a.rooms]
    samples = [make_sample(k, SampleSpec(family="complex", seed=a.seed)) for k in indices]
    off = np.array([abs(np.degrees(dominant_orientation_rad(s.walks[0].xy_m))) for s in samples])
    print(
        f"{len(samples)} rooms: axis estimate off by median {np.median(off):.1f} deg, p75 "
        f"{np.percentile(off, 75):.1f}; more than 10 deg in {np.mean(off > 10):.0%}, more than 20 deg in "
        f"{np.mean(off > 20):.0%}\n"
    )
    models = load_cascade()
    method = cascade_method(models)
    print("| alignment | interior F1 | doors F1 | furniture F1 | footprint IoU |\n|---|---:|---:|---:|---:|")
    for label, rotation in (("estimated axes (w2m plan)", None), ("true axes (oracle)", 0.0)):
        prepared = [prepare_walk(s.walks[0], rotation_rad=rotation) for s in samples]
        plans = plan_prepared(prepared, method, models.version)
        t = aggregate_scores([score_plan(p, s.grid) for p, s in zip(plans, samples, strict=True)], label)
        print(
            f"| {label} | {t.interior.f1:.3f} | {t.doors.f1:.3f} | {t.furniture.f1:.3f} | {t.footprint_iou:.3f} |"
        )


if __name__ == "__main__":
    main()
