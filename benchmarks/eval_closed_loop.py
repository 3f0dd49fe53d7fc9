"""Closed loop: simulated walk -> simulated phone IMU log -> PDR -> cascade plan, against the true walk.

Usage::

    .venv/bin/python benchmarks/eval_closed_loop.py [--rooms 100] [--seed 0] [--speed-range LO HI]
        [--pdr-min-peak X] [--per-step] [--pocket-prob 0.25] [--write-logs DIR]

Rooms: the first ``--rooms`` test rooms (index % 10 == 9, see ``w2m_core.synth.dataset.split_of``) of
the ``complex`` family with ``--seed`` (seed 0 is the shipped ``data/complex`` set), one simulated walk
each (``SampleSpec`` defaults; ``--speed-range`` overrides the walking speed range, same rooms).

For each room: :func:`w2m_core.synth.imu.simulate_imu` with parameters drawn per room (rate 30-100 Hz,
noise, biases, tilt, heading drift, still durations, pocketing with ``--pocket-prob``), then
:func:`w2m_core.odometry.pdr_walk` (default ``PdrParams``: the adaptive step detector; ``--pdr-min-peak X``
uses the fixed-threshold detector it replaced instead, height and prominence at least X m/s^2 and lone
peaks kept, so ``--pdr-min-peak 1.0`` gives the numbers from before it; ``--per-step`` integrates one
sample per step at its peak instead of the dense track, ``PdrParams.dense_track``). The PDR walk is moved onto the true walk by the least-squares rigid fit
(:func:`w2m_core.synth.imu.rigid_align_to_truth`, i.e. perfect registration: only the shape error of
the odometry is left) and both walks are planned by the shipped cascade (``storage.models.load_cascade``,
``w2m_core.pipeline.plan_many``) and scored with ``w2m_core.metrics.score_plan`` (``align="none"``),
as ``w2m eval`` does. Printed: precision / recall / F1 per element and footprint IoU for (a) the true
walk, (b) the same walk "measured-like" (the odometry-error model of the ``measured`` data set the
cascade issue's measured-like numbers come from, :func:`w2m_core.synth.walks.apply_odometry_error`,
moved onto the true walk by the same rigid fit), so that the PDR walk is compared with it on the same
rooms, and (c) the IMU -> PDR walk, the odometry RMSE (at the true walk's samples) and path-length
ratio, median and 90th percentile, and the steps PDR found more than 0.3 s before the walk starts or
after it ends (false steps while standing still: hand fiddling, pocket moves).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from storage.models import load_cascade
from w2m_core.cascade import cascade_method
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.odometry import PdrParams, pdr_steps, pdr_walk
from w2m_core.pipeline import plan_many
from w2m_core.synth.dataset import SampleSpec, make_sample, split_of
from w2m_core.synth.imu import ImuSimParams, rigid_align_to_truth, simulate_imu, write_android_log
from w2m_core.synth.walks import OdometryErrorParams, WalkSimParams, apply_odometry_error
from w2m_core.types import Walk


def varied_params(rng: np.random.Generator, pocket_prob: float) -> ImuSimParams:
    """IMU simulation parameters drawn for one room."""
    pitch = float(rng.uniform(0.0, 0.7))
    noise = float(rng.uniform(0.5, 2.0))  # one factor on every noise level
    return ImuSimParams(
        rate_hz=float(rng.uniform(30.0, 100.0)),
        start_unix_s=1.6e9 + float(rng.uniform(0.0, 3e7)),
        still_start_range_s=(1.0, 5.0),
        still_end_range_s=(1.0, 5.0),
        pitch_range_rad=(pitch, pitch + 0.1),
        roll_range_rad=(-0.2, 0.2),
        heading_offset_range_rad=(-0.2, 0.2),
        tilt_variation_std_rad=float(rng.uniform(0.02, 0.08)),
        pocket_prob=pocket_prob,
        accel_noise_std_mps2=0.03 * noise,
        accel_bias_std_mps2=0.05 * noise,
        gyro_noise_std_radps=0.005 * noise,
        gyro_bias_std_radps=0.003 * noise,
        mag_disturbance_std_ut=4.0 * noise,
        rv_heading_rw_rad_per_sqrt_s=0.003 * noise,
        rv_heading_noise_std_rad=0.005 * noise,
        rv_tilt_error_std_rad=0.01 * noise,
    )


def measured_like(walk: Walk, rng: np.random.Generator) -> tuple[Walk, float]:
    """The walk with the data set's odometry-error model, and its clock minus the walk's clock.

    :func:`w2m_core.synth.walks.apply_odometry_error` with its default parameters (those of the
    ``measured`` data set the cascade is evaluated on) prepends ``n0`` still samples drawn first from
    ``rng``; the draw is repeated on a copy to know the offset ``n0 dt``.
    """
    params = OdometryErrorParams()
    dt = float(np.median(np.diff(walk.t_s)))
    n0 = round(float(copy.deepcopy(rng).uniform(*params.still_start_range_s)) / dt)
    return apply_odometry_error(walk, rng, params), n0 * dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rooms", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--speed-range", type=float, nargs=2, default=None, metavar=("LO", "HI"))
    ap.add_argument(
        "--pdr-min-peak",
        type=float,
        default=None,
        metavar="X",
        help="the former fixed-threshold step detector at X m/s^2 (1.0: before the adaptive detector)",
    )
    ap.add_argument(
        "--per-step",
        action="store_true",
        help="PDR with one sample per step at its peak (PdrParams(dense_track=False)), as before the dense track",
    )
    ap.add_argument("--pocket-prob", type=float, default=0.25)
    ap.add_argument("--write-logs", type=Path, default=None, help="also write each log (.txt.gz) here")
    a = ap.parse_args()
    torch.set_num_threads(2)
    walk_params = WalkSimParams()
    if a.speed_range is not None:
        walk_params = dataclasses.replace(walk_params, speed_range_mps=tuple(a.speed_range))
    spec = SampleSpec(family="complex", seed=a.seed, walk=walk_params)
    pdr = PdrParams(dense_track=not a.per_step)
    if a.pdr_min_peak is not None:
        x = a.pdr_min_peak
        pdr = dataclasses.replace(
            pdr,
            step_min_peak_mps2=x,
            step_min_prominence_mps2=x,
            step_floor_peak_mps2=x,
            step_floor_prominence_mps2=x,
            min_bout_steps=1,
        )
    indices = [k for k in range(10 * a.rooms + 10) if split_of(k) == "test"][: a.rooms]

    t0 = time.perf_counter()
    samples = [make_sample(k, spec) for k in indices]
    true_walks: list[Walk] = []
    pdr_walks: list[Walk] = []
    measured_walks: list[Walk] = []
    rmse: list[float] = []
    rmse_measured: list[float] = []
    ratio: list[float] = []
    rates: list[float] = []
    outside: list[int] = []
    for k, s in zip(indices, samples, strict=True):
        rng = np.random.default_rng([a.seed, k, 7])
        walk = s.walks[0]
        params = varied_params(rng, a.pocket_prob)
        log = simulate_imu(walk, rng, params)
        if a.write_logs is not None:
            a.write_logs.mkdir(parents=True, exist_ok=True)
            write_android_log(log, a.write_logs / f"room{k:05d}.txt.gz")
        est = pdr_walk(log, pdr)
        t_step = pdr_steps(log, pdr).t_s
        wp_t = log.waypoints.t_s
        outside.append(int(np.sum((t_step < wp_t[0] - 0.3) | (t_step > wp_t[-1] + 0.3))))
        moved, err = rigid_align_to_truth(est, walk, float(log.waypoints.t_s[0] - walk.t_s[0]))
        true_walks.append(walk)
        pdr_walks.append(moved)
        rmse.append(err)
        measured, offset_s = measured_like(walk, np.random.default_rng([a.seed, k, 11]))
        moved_m, err_m = rigid_align_to_truth(measured, walk, offset_s)
        measured_walks.append(moved_m)
        rmse_measured.append(err_m)
        ratio.append(est.length_m / walk.length_m)
        rates.append(params.rate_hz)
    t_sim = time.perf_counter() - t0

    models = load_cascade()
    method = cascade_method(models)
    tables = []
    for label, walks in (
        ("true walk", true_walks),
        ("measured-like", measured_walks),
        ("IMU->PDR", pdr_walks),
    ):
        plans = plan_many([[w] for w in walks], method, models.version)
        scores = [score_plan(p, s.grid, align="none") for p, s in zip(plans, samples, strict=True)]
        tables.append(aggregate_scores(scores, label))
    t_all = time.perf_counter() - t0

    speed = [w.length_m / w.duration_s for w in true_walks]
    detector = (
        f"fixed step threshold {a.pdr_min_peak} m/s^2"
        if a.pdr_min_peak is not None
        else "adaptive step detector"
    )
    print(
        f"{len(samples)} complex test rooms (seed {a.seed}, walk speed range {walk_params.speed_range_mps} m/s, "
        f"median walk: {np.median(speed):.2f} m/s on average, {np.median([w.length_m for w in true_walks]):.1f} m), IMU {min(rates):.0f}-{max(rates):.0f} Hz, pocket_prob {a.pocket_prob}, "
        f"PDR {detector}; cascade {models.version}; "
        f"{t_sim:.1f} s simulation + PDR, {t_all:.1f} s in all"
    )
    print()
    print("| walk | element | precision | recall | F1 | rooms (P/R) |")
    print("|---|---|---:|---:|---:|---|")
    for tab in tables:
        for row in tab.rows:
            print(
                f"| {tab.method} | {row.element} | {row.precision:.3f} | {row.recall:.3f} | {row.f1:.3f} | "
                f"{row.n_rooms_precision} / {row.n_rooms_recall} |"
            )
        print(f"| {tab.method} | footprint IoU | | | {tab.footprint_iou:.3f} | {tab.n_rooms_iou} |")
    r, q = np.asarray(rmse), np.asarray(ratio)
    print()
    print(
        f"odometry after the rigid fit: RMSE median {np.median(r):.3f} m, p90 {np.percentile(r, 90):.3f} m, "
        f"max {r.max():.3f} m; PDR / true path length median {np.median(q):.3f}, "
        f"p10 {np.percentile(q, 10):.3f}, p90 {np.percentile(q, 90):.3f}"
    )
    print(
        f"measured-like walks after the same fit: RMSE median {np.median(rmse_measured):.3f} m, "
        f"p90 {np.percentile(rmse_measured, 90):.3f} m"
    )
    o = np.asarray(outside)
    print(
        f"steps while standing still (> 0.3 s outside the walk): {int(o.sum())} in {len(o)} rooms, "
        f"{int(np.count_nonzero(o))} rooms with any"
    )
    if not all(math.isfinite(x) for x in rmse):  # pragma: no cover - a diagnostic, not expected
        print("warning: some RMSE are not finite")


if __name__ == "__main__":
    main()
