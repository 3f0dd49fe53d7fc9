"""Does fusing several walks of one room help? Cascade on 1, 2 and 4 walks per room.

Run: ``.venv/bin/python benchmarks/eval_fusion.py [--rooms 150]``. Rooms of the ``complex`` family
(seed 777, not a seed of any shipped data set) with four simulated walks each. Two settings:

- *registered*: walks 2-4 are moved into random frames (random rotation, translation) and registered
  back with :func:`w2m_core.fusion.fuse_walks`;
- *oracle*: walks share the room frame, their inverse-distance maps are fused by maximum without
  registration (what perfect registration would give).

The plan comes back in the first walk's frame and is scored against the room (paper's metrics).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from storage.models import load_cascade
from w2m_core.cascade import run_cascade
from w2m_core.fusion import fuse_walks
from w2m_core.grid import align_walk, walk_idm
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.pipeline import grid_to_plan
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.types import Walk


def _moved(w: Walk, rng: np.random.Generator) -> Walk:
    th = rng.uniform(-np.pi, np.pi)
    r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return Walk(w.t_s, w.xy_m @ r.T + rng.uniform(-50, 50, 2))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=150)
    a = ap.parse_args()
    torch.set_num_threads(2)
    models = load_cascade()
    rng = np.random.default_rng(0)
    samples = [
        make_sample(k, SampleSpec(family="complex", seed=777, walks_per_room=4)) for k in range(a.rooms)
    ]
    for setting in ("oracle", "registered"):
        for n in (1, 2, 4):
            scores = []
            for s in samples:
                if setting == "oracle":
                    _first, tf = align_walk(s.walks[0])
                    grid_walks = [Walk(w.t_s, tf.walk_to_grid(w.xy_m)) for w in s.walks[:n]]
                    idm = np.max(np.stack([walk_idm(g) for g in grid_walks]), axis=0)
                else:
                    fused = fuse_walks([s.walks[0], *(_moved(w, rng) for w in s.walks[1:n])])
                    idm, tf = fused.idm, fused.transform
                ((grid, conf),) = run_cascade(models, idm[None])
                plan = grid_to_plan(grid, tf, idm, models.version, conf, n_walks=n)
                t = s.grid
                scores.append(score_plan(plan, t))
            tab = aggregate_scores(scores, f"{setting} {n}")
            print(
                f"{setting:>10}, {n} walk(s): interior F1 {tab.interior.f1:.3f}, doors F1 {tab.doors.f1:.3f}, "
                f"furniture F1 {tab.furniture.f1:.3f}, IoU {tab.footprint_iou:.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
