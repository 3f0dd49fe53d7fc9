"""How well the walk's dominant orientation finds its room's axes (cascade v2 target: 95 % within 5 degrees).

The rooms of a data set are axis-aligned in the grid frame and their walks are stored in it, so the
error of :func:`w2m_core.grid.dominant_orientation_rad` on a walk is its angle to the nearest multiple
of 90 degrees. Reports, for the test split's first walks, the share within 2, 5 and 10 degrees, the
median and the 90th percentile, for all rooms and per walk behaviour.

Usage::

    .venv/bin/python benchmarks/eval_orientation.py /tmp/v2/complex /tmp/v2/measured /tmp/v2/real [--alternatives]

Results in docs/benchmarks.md ("Cascade v2: the test bench").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import MultiPoint

from storage.datasets import iter_split
from w2m_core.grid import dominant_orientation_rad, resample_polyline

_GRID_RAD = np.radians(np.arange(-45.0, 45.0, 0.25))


def _fold_deg(a_deg: float) -> float:
    """Angle to the nearest multiple of 90 degrees."""
    return abs((a_deg + 45.0) % 90.0 - 45.0)


def _vote_deg(theta_rad: np.ndarray, weight: np.ndarray, kappa: float = 20.0) -> float:
    score = (weight[:, None] * np.exp(kappa * (np.cos(4 * (_GRID_RAD[None] - theta_rad[:, None])) - 1))).sum(
        0
    )
    return float(np.degrees(_GRID_RAD[np.argmax(score)]))


def _min_area_rectangle_deg(xy: np.ndarray) -> float:
    c = np.asarray(shapely.minimum_rotated_rectangle(MultiPoint(xy)).exterior.coords)
    return float(np.degrees(np.arctan2(c[1, 1] - c[0, 1], c[1, 0] - c[0, 0])))


def _hull_edges_deg(xy: np.ndarray) -> float:
    e = np.diff(np.asarray(MultiPoint(xy).convex_hull.exterior.coords), axis=0)
    return _vote_deg(np.arctan2(e[:, 1], e[:, 0]), np.hypot(e[:, 0], e[:, 1]))


def _steps_deg(xy: np.ndarray) -> float:
    p = resample_polyline(xy, 0.1)
    d = p[3:] - p[:-3]
    return _vote_deg(np.arctan2(d[:, 1], d[:, 0]), np.ones(len(d)))


ALTERNATIVES = {
    "minimum-area rectangle": _min_area_rectangle_deg,
    "hull edges, length-weighted": _hull_edges_deg,
    "0.3 m steps": _steps_deg,
}
"""Other estimators tried (``--alternatives``): none is used by the pipeline."""


def _row(label: str, err_deg: np.ndarray) -> str:
    if err_deg.size == 0:
        return f"| {label} | 0 | - | - | - | - | - |"
    within = [f"{np.mean(err_deg <= d):.1%}" for d in (2.0, 5.0, 10.0)]
    return (
        f"| {label} | {err_deg.size} | {' | '.join(within)} | {np.median(err_deg):.2f} | "
        f"{np.percentile(err_deg, 90):.2f} |"
    )


def main() -> None:
    """Print one Markdown table per data set."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("data", type=Path, nargs="+")
    ap.add_argument("--split", default="test")
    ap.add_argument("--n", type=int, default=None)
    ap.add_argument("--alternatives", action="store_true", help="also score the other estimators")
    args = ap.parse_args()
    for root in args.data:
        errs, behaviours, others = [], [], {k: [] for k in ALTERNATIVES}
        for s in iter_split(root, args.split, args.n):
            xy = s.walks[0].xy_m
            errs.append(_fold_deg(float(np.degrees(dominant_orientation_rad(xy)))))
            behaviours.append(s.behaviours[0] if s.behaviours else "unknown")
            for name, estimate in ALTERNATIVES.items() if args.alternatives else ():
                others[name].append(_fold_deg(estimate(xy)))
        e, b = np.array(errs), np.array(behaviours)
        print(f"\n{root} [{args.split}]\n")
        print("| walks | rooms | within 2° | within 5° | within 10° | median ° | 90th pct ° |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        print(_row("all", e))
        for name in ("tour", "visits", "wander"):
            print(_row(name, e[b == name]))
        for name, values in others.items() if args.alternatives else ():
            print(_row(f"all, {name}", np.array(values)))


if __name__ == "__main__":
    main()
