"""Odometry accuracy on the 26 real Android recordings of the ILC 2.0 site-1 sample.

Usage::

    python benchmarks/eval_ilc_odometry.py [--data ../shared/data/ilc-site1] [--fit-k] [--fixed-threshold 1.0]

For every recording with at least 3 waypoints, each estimated walk is rigidly aligned to the
waypoints (a 2-D rotation and translation fitted by least squares on the walk's positions at the
waypoint times, no scale); we report the RMSE at the waypoint times and the error at the last
waypoint, per file and as medians, for (a) PDR (Weinberg steps, rotation-vector heading, Manhattan
regularisation), (b) the same without Manhattan regularisation, (c) the fixed-stride (0.7 m) baseline.

``--fit-k`` recomputes the Weinberg constant K on the F1 recordings only (waypoint path length over
the sum of Weinberg factors between the first and the last waypoint, median over files) and reports
F1 (train) and F2 (held out) medians separately. ``--fixed-threshold X`` replaces the adaptive step
detector by the fixed-threshold one it replaced (height and prominence at least X m/s^2, lone peaks
kept; X = 1.0 gives the numbers from before the adaptive detector). ``--per-step`` integrates one sample
per step at its peak instead of the dense track (``PdrParams.dense_track``). Waypoints never feed the
odometry.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from w2m_core.odometry import PdrParams, fixed_stride_walk, pdr_steps, pdr_walk
from w2m_core.recordings import read_android_log
from w2m_core.types import ImuLog, Walk

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "ilc-site1"


def rigid_align_errors(
    walk: Walk, t_s: NDArray[np.float64], xy_m: NDArray[np.float64]
) -> tuple[float, float]:
    """RMSE at the waypoint times and error at the last waypoint after a least-squares rigid fit."""
    p = np.c_[np.interp(t_s, walk.t_s, walk.xy_m[:, 0]), np.interp(t_s, walk.t_s, walk.xy_m[:, 1])]
    pc, qc = p.mean(axis=0), xy_m.mean(axis=0)
    a, b = p - pc, xy_m - qc
    h = a.T @ b
    theta = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    r = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    err = np.linalg.norm(a @ r.T - b, axis=1)
    return float(np.sqrt(np.mean(err**2))), float(err[-1])


def fit_k(logs: list[ImuLog], params: PdrParams) -> float:
    ratios = []
    for log in logs:
        steps = pdr_steps(log, dataclasses.replace(params, weinberg_k=1.0))
        wp = log.waypoints
        inside = (steps.t_s >= wp.t_s[0]) & (steps.t_s <= wp.t_s[-1])
        factors = float(np.sum(steps.length_m[inside]))
        truth = float(np.sum(np.linalg.norm(np.diff(wp.xy_m, axis=0), axis=1)))
        if factors > 0:
            ratios.append(truth / factors)
    return float(np.median(ratios))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--fit-k", action="store_true", help="fit K on F1 and report F1/F2 separately")
    ap.add_argument("--threshold-deg", type=float, default=None)
    ap.add_argument(
        "--fixed-threshold",
        type=float,
        default=None,
        metavar="X",
        help="the former fixed-threshold step detector at X m/s^2 (1.0: before the adaptive detector)",
    )
    ap.add_argument(
        "--per-step",
        action="store_true",
        help="one sample per step at its peak (PdrParams(dense_track=False), the integration before the dense track)",
    )
    args = ap.parse_args()
    files = sorted(args.data.glob("*/path_data_files/*.txt*"))
    if not files:
        raise SystemExit(f"no recordings under {args.data}")
    logs = {f: read_android_log(f) for f in files}
    logs = {f: log for f, log in logs.items() if log.waypoints.n_points >= 3}
    params = PdrParams(dense_track=not args.per_step)
    if args.threshold_deg is not None:
        params = dataclasses.replace(params, manhattan_threshold_deg=args.threshold_deg)
    if args.fixed_threshold is not None:
        x = args.fixed_threshold
        params = dataclasses.replace(
            params,
            step_min_peak_mps2=x,
            step_min_prominence_mps2=x,
            step_floor_peak_mps2=x,
            step_floor_prominence_mps2=x,
            min_bout_steps=1,
        )
    if args.fit_k:
        k = fit_k([log for f, log in logs.items() if f.parts[-3] == "F1"], params)
        print(f"K fitted on F1 ({sum(f.parts[-3] == 'F1' for f in logs)} files): {k:.4f}\n")
        params = dataclasses.replace(params, weinberg_k=k)
    raw = dataclasses.replace(params, manhattan=False)
    rows = []
    for f, log in logs.items():
        wp = log.waypoints
        res = []
        for walk in (pdr_walk(log, params), pdr_walk(log, raw), fixed_stride_walk(log, 0.7, params)):
            res.append(rigid_align_errors(walk, wp.t_s, wp.xy_m))
        rows.append((f, wp.n_points, pdr_steps(log, params).n_steps, res))
    detector = (
        f"fixed step threshold {args.fixed_threshold} m/s^2"
        if args.fixed_threshold is not None
        else "adaptive step detector (PdrParams defaults)"
    )
    print(
        f"K = {params.weinberg_k:.4f} m/(m/s^2)^0.25, Manhattan threshold {params.manhattan_threshold_deg} deg, "
        f"{detector}; {sum(r[2] for r in rows)} steps in all\n"
    )
    print(
        "| floor | recording | waypoints | steps | PDR+Manhattan RMSE (m) | last (m) | PDR raw RMSE (m) | last (m) "
        "| fixed 0.7 m RMSE (m) | last (m) |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for f, n, n_steps, res in rows:
        cells = " | ".join(f"{r:.2f} | {e:.2f}" for r, e in res)
        print(f"| {f.parts[-3]} | {f.name.split('.')[0]} | {n} | {n_steps} | {cells} |")
    for label, sel in (
        ("all", lambda f: True),
        ("F1", lambda f: f.parts[-3] == "F1"),
        ("F2", lambda f: f.parts[-3] == "F2"),
    ):
        sub = [res for f, _, _, res in rows if sel(f)]
        if not sub:
            continue
        med = [statistics.median(r[i][j] for r in sub) for i in range(3) for j in range(2)]
        cells = " | ".join(f"**{m:.2f}**" for m in med)
        print(f"| median {label} | ({len(sub)} files) | | | {cells} |")


if __name__ == "__main__":
    main()
