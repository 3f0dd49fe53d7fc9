"""Room orientation by the footprint network's confidence against the walk's dominant orientation.

The rooms of a data set are axis-aligned in the stored grid frame and their walks are stored in it,
so an estimate's error is its angle to the nearest multiple of 90 degrees. For the first test walks
of each data set this prints, for :func:`w2m_core.grid.dominant_orientation_rad` and for
:func:`w2m_core.orientation.search_orientations_rad` with each score, the share within 2, 5 and 10
degrees, the median and the 90th percentile, overall and per walk behaviour, and the seconds per walk
(single-threaded CPU unless ``--threads``; the search's time is for all its scores together:
they share the coarse forward pass, and each adds its own refinement).

Usage::

    .venv/bin/python benchmarks/eval_orientation_search.py /tmp/orient/complex /tmp/orient/measured \
        /tmp/orient/real --n 300 --models w2m_core/weights/cascade-v1

A model set whose footprint network reads the walk channels (cascade v2) is given them
(:func:`w2m_core.nn.walk_channels`), the paper's networks the inverse-distance map.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from storage.datasets import iter_split
from storage.models import load_cascade
from w2m_core.grid import dominant_orientation_rad, walk_idm
from w2m_core.nn import walk_channels
from w2m_core.orientation import SCORES, OrientationSearchParams, search_orientations_by_score_rad
from w2m_core.params import GridParams
from w2m_core.types import Walk


def _fold_deg(a_deg: np.ndarray) -> np.ndarray:
    """Angles to the nearest multiple of 90 degrees."""
    out: np.ndarray = np.abs((a_deg + 45.0) % 90.0 - 45.0)
    return out


def _row(label: str, err_deg: np.ndarray, s_per_walk: float | None = None) -> str:
    t = "" if s_per_walk is None else f" {s_per_walk:.3f} |"
    if err_deg.size == 0:
        return f"| {label} | 0 | - | - | - | - | - |{' - |' if s_per_walk is not None else ''}"
    within = [f"{np.mean(err_deg <= d):.1%}" for d in (2.0, 5.0, 10.0)]
    return (
        f"| {label} | {err_deg.size} | {' | '.join(within)} | {np.median(err_deg):.2f} | "
        f"{np.percentile(err_deg, 90):.2f} |{t}"
    )


def main() -> None:
    """Print one Markdown table per data set."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("data", type=Path, nargs="+")
    ap.add_argument("--split", default="test")
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--scores", nargs="+", default=list(SCORES), choices=SCORES)
    ap.add_argument("--coarse-step-deg", type=float, default=OrientationSearchParams().coarse_step_deg)
    ap.add_argument("--reach-m", type=float, default=OrientationSearchParams().reach_m)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--models", type=Path, default=None, help="model folder (default: the shipped one)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    grid = GridParams()
    models = load_cascade() if args.models is None else load_cascade(args.models)
    base = OrientationSearchParams(
        coarse_step_deg=args.coarse_step_deg,
        reach_m=args.reach_m,
        temperature=models.temperatures.get("interior", 1.0),
    )

    def make_input(w: Walk) -> np.ndarray:
        if models.footprint.in_channels == 1:  # the paper's input (w2m-cascade-1)
            return walk_idm(w, grid)[None]
        return walk_channels(w, grid)  # cascade v2: the walk's four maps

    for root in args.data:
        samples = list(iter_split(root, args.split, args.n))
        walks = [s.walks[0] for s in samples]
        b = np.array([s.behaviours[0] if s.behaviours else "unknown" for s in samples])
        t0 = time.perf_counter()
        dom = np.array([dominant_orientation_rad(w.xy_m) for w in walks])
        results = {
            "dominant_orientation_rad": (_fold_deg(np.degrees(dom)), (time.perf_counter() - t0) / len(walks))
        }
        t0 = time.perf_counter()
        est = search_orientations_by_score_rad(walks, models.footprint, make_input, grid, base, args.scores)
        secs = (time.perf_counter() - t0) / len(walks)  # all scores together
        for score in args.scores:
            results[f"search, {score}"] = (_fold_deg(np.degrees(est[score])), secs)
        print(f"\n{root} [{args.split}, {len(walks)} walks]\n")
        print("| method, walks | n | within 2° | within 5° | within 10° | median ° | 90th pct ° | s / walk |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
        for name, (err, secs) in results.items():
            print(_row(f"{name}, all", err, secs))
            for beh in ("tour", "visits", "wander"):
                print(_row(f"{name}, {beh}", err[b == beh]))


if __name__ == "__main__":
    main()
