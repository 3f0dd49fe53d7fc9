"""Does fusing several walks of one room help? The cascade on 1, 2 and 4 walks per room.

Run: ``.venv/bin/python benchmarks/eval_fusion.py --split val --rooms 500`` (to choose the door
pooling rule) and ``--split test`` (to report). The rooms are the first ``--rooms`` rooms of the split
of the project's ``complex`` data set (``w2m data make --family complex --seed 0``, simulated walks;
validation: room index % 10 == 8, test: == 9), regenerated on the fly with four walks each: the room
and its first walk are those of the stored data set, walks 2-4 are new draws; with ``--vary-ends``
every walk's ends vary as in ``data/v2`` (on the door line, further in, or mid-room) instead of the
planners' ends in front of a door (``--mid-room-prob P``: the same with chance P that an end is cut
back 1-4 m into the room, a phone switched on late), and ``--end-weight`` sets how much the walks' ends weigh in their
registration (:data:`w2m_core.fusion.END_WEIGHT`). Settings:

- *oracle*: the walks share the room frame and are fused without registration
  (``prepare_walks(..., same_frame=True)``), what perfect registration would give;
- *registered*: walks 2-4 are moved into random frames (rotation, translation up to 50 m) and
  registered back by :func:`w2m_core.fusion.fuse_walks`;
- *north-up*: as *registered*, but each walk's heading is off north only by a normal error of
  ``--north-up-std-deg`` and the walks are flagged north-up;
- *georeferenced*: as *north-up*, but each walk's frame starts at its first sample (as a lon/lat
  trajectory is read) and carries an anchor (:mod:`w2m_core.geo`) that puts that first fix off by a
  normal error of ``--geo-std-m`` per axis.

Every room goes through :func:`w2m_core.pipeline.plan_prepared` with the shipped cascade, once per
configuration ``POOLING:THRESHOLD[:DOOR_THRESHOLD[:FURNITURE_THRESHOLD[:POOLED_DOOR_THRESHOLD]]]``
of ``--configs`` (``CascadeParams.door_pooling``; the interior threshold of rooms with several walks,
``fused_interior_threshold`` and ``single_network_fused_threshold``, whichever network reads the
fused maps; ``fused_door_threshold``, ``fused_furniture_threshold`` and
``pooled_door_threshold``, by default ``CascadeParams``'; the default ``max:0.5`` is what ``w2m`` ships for
``w2m-cascade-2.1``; ``--set NAME=VALUE`` fixes any other ``CascadeParams`` field), and the plan, in the first walk's frame, is
scored against the room (paper's metrics, :func:`w2m_core.metrics.score_plan`). ``--heuristic`` adds
the heuristic baseline (each walk planned, plans merged). ``--what-registration-costs`` adds, after
each row of registered walks, the same rooms with the registration's errors partly taken away (good
fits moved exactly in place, bad fits left out, both: :func:`_what_if`), which tells what more
precise registration, and what telling bad fits apart, could still gain. Registration runs in ``--workers``
processes. One walk gives the same plan in both settings and under every configuration, so it is
scored once; as a reference, each cascade configuration is also scored on rooms of two copies of the
first walk ("one walk twice"), i.e. one walk's evidence under the fused interior threshold.
"""

from __future__ import annotations

import argparse
import functools
import pickle
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import cast, get_args

import numpy as np
import torch

from storage.models import load_cascade
from w2m_core.baseline import BASELINE_VERSION, heuristic_method
from w2m_core.cascade import CascadeParams, DoorPooling, cascade_method
from w2m_core.fusion import END_WEIGHT, MIN_MARGIN
from w2m_core.geo import GeoAnchor, local_m_to_lonlat
from w2m_core.grid import walk_idm
from w2m_core.metrics import aggregate_scores, score_plan
from w2m_core.params import GridParams
from w2m_core.pipeline import plan_prepared
from w2m_core.pipeline import prepare_walks as _prepare_walks
from w2m_core.synth.dataset import Sample, SampleSpec, make_sample
from w2m_core.synth.fused import turned_walk
from w2m_core.synth.walks import WalkEndParams
from w2m_core.types import FramedWalk, PreparedRoom, RoomRegistration, Walk, WalkFrame

WALK_COUNTS = (1, 2, 4)
SETTINGS = ("oracle", "registered", "north-up", "georeferenced")
GEO_ANCHOR = GeoAnchor(8.5417, 47.3769)  # where the first walk's frame lies; any point would do
SPLIT_REMAINDER = {"val": 8, "test": 9}


def _moved(w: Walk, rng: np.random.Generator) -> Walk:
    th = rng.uniform(-np.pi, np.pi)
    return turned_walk(w, th, rng.uniform(-50, 50, 2))


def _north_up_moved(w: Walk, turn_rad: float, rng: np.random.Generator) -> Walk:
    return turned_walk(w, turn_rad, rng.uniform(-50, 50, 2))


def _prepare_room(
    job: tuple[int, int, str, float, float, float, float | None],
) -> tuple[Sample, dict[tuple[str, int], PreparedRoom]]:
    """A room with four walks and its prepared inputs for every setting and walk count."""
    index, seed, family, north_std_deg, geo_std_m, end_weight, mid_room_prob = job
    ends = None if mid_room_prob is None else WalkEndParams(mid_room_prob=mid_room_prob)
    spec = SampleSpec(family=family, seed=seed, walks_per_room=max(WALK_COUNTS), ends=ends)  # type: ignore[arg-type]
    s = make_sample(index, spec)
    prepare_walks = functools.partial(_prepare_walks, end_weight=end_weight)
    rng = np.random.default_rng([1, index])  # the random frames, the same whatever the worker
    moved = [s.walks[0], *(_moved(w, rng) for w in s.walks[1:])]
    prepared = {("oracle", n): prepare_walks(s.walks[:n], same_frame=True) for n in WALK_COUNTS}
    # registered with every walk fused (min_margin 0), so that --min-margins can gate them afterwards
    prepared |= {("registered", n): prepare_walks(moved[:n], min_margin=0.0) for n in WALK_COUNTS if n > 1}
    prepared[("registered", 1)] = prepared[("oracle", 1)]  # one walk: nothing to register
    # north-up: every walk's heading off north by an error drawn with the ILC recordings' spread
    heading = np.random.default_rng([2, index]).normal(0.0, np.deg2rad(north_std_deg), len(s.walks))
    north = [
        s.walks[0],
        *(_north_up_moved(w, h - heading[0], rng) for w, h in zip(s.walks[1:], heading[1:], strict=True)),
    ]
    prepared |= {
        ("north-up", n): prepare_walks(
            [FramedWalk(w, WalkFrame(north_up=True)) for w in north[:n]], min_margin=0.0
        )
        for n in WALK_COUNTS
        if n > 1
    }
    prepared[("north-up", 1)] = prepared[("oracle", 1)]
    # georeferenced: each walk in metres east and north of its first fix, as read from lon/lat, with
    # the north-up walks' heading errors and an anchor (that first fix) off by a normal position error
    # of geo_std_m per axis
    geo_rng = np.random.default_rng([3, index])
    geo_walks, anchors = [s.walks[0]], [GEO_ANCHOR]
    for w, h in zip(s.walks[1:], heading[1:], strict=True):
        origin = w.xy_m[0]
        geo_walks.append(turned_walk(Walk(w.t_s, w.xy_m - origin), h - heading[0]))
        lon, lat = local_m_to_lonlat(GEO_ANCHOR, (origin + geo_rng.normal(0.0, geo_std_m, 2))[None])[0]
        anchors.append(GeoAnchor(float(lon), float(lat)))
    prepared |= {
        ("georeferenced", n): prepare_walks(
            [
                FramedWalk(w, WalkFrame(north_up=True, anchor=a))
                for w, a in zip(geo_walks[:n], anchors[:n], strict=True)
            ],
            min_margin=0.0,
        )
        for n in WALK_COUNTS
        if n > 1
    }
    prepared[("georeferenced", 1)] = prepared[("oracle", 1)]
    return s, prepared


def _row(label: str, scores: Sequence[object]) -> str:
    t = aggregate_scores(scores, label)  # type: ignore[arg-type]
    cells = []
    for e in (t.interior, t.doors, t.furniture):
        cells += [f"{e.precision:.3f}", f"{e.recall:.3f}", f"**{e.f1:.3f}**"]
    return f"| {label} | " + " | ".join(cells) + f" | {t.footprint_iou:.3f} |"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--split", choices=tuple(SPLIT_REMAINDER), default="test")
    ap.add_argument("--rooms", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0, help="seed of the data set (the project's complex set: 0)")
    ap.add_argument("--family", default="complex")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--configs",
        default="max:0.5",
        help="comma-separated POOLING:THRESHOLD[:DOOR_THRESHOLD[:FURNITURE_THRESHOLD[:POOLED_DOOR_THRESHOLD]]] "
        "(door pooling rule, fused interior threshold, door threshold of rooms with several walks when "
        "the models have a fused door network, furniture threshold of such rooms, door threshold of "
        "such rooms when their walks' door probabilities are pooled; module docstring)",
    )
    ap.add_argument("--heuristic", action="store_true", help="also score the heuristic baseline")
    ap.add_argument(
        "--min-margins",
        default=f"{MIN_MARGIN:g}",
        help="comma-separated registration margins: a registered walk below one is not fused "
        "(one 'registered' setting per value; 0 fuses every walk)",
    )
    ap.add_argument(
        "--north-up-std-deg",
        type=float,
        default=8.3,
        help="standard deviation of each walk's heading error from north in the north-up setting "
        "(8.3: the ILC site-1 recordings, benchmarks/eval_north_up.py)",
    )
    ap.add_argument(
        "--geo-std-m",
        type=float,
        default=1.0,
        help="standard deviation, per axis, of the position error of each walk's anchor in the "
        "georeferenced setting (metres)",
    )
    ap.add_argument(
        "--registration-only", action="store_true", help="print how well the walks registered, plan nothing"
    )
    ap.add_argument("--models", type=Path, help="model folder (default: the shipped one)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        help="NAME=VALUE: a CascadeParams field fixed for every configuration",
    )
    ap.add_argument(
        "--end-weight",
        type=float,
        default=END_WEIGHT,
        help="weight of the walks' ends in their registration (w2m_core.fusion.END_WEIGHT)",
    )
    ap.add_argument(
        "--vary-ends",
        action="store_true",
        help="walk ends vary as in data/v2 (on the door line, further in, or mid-room) instead of the planners'",
    )
    ap.add_argument(
        "--mid-room-prob",
        type=float,
        default=None,
        help="as --vary-ends, with this chance (instead of data/v2's) that a walk end is cut back into the room",
    )
    ap.add_argument(
        "--what-registration-costs",
        action="store_true",
        help="after each registered row, the same rooms with the good fits put exactly in place, "
        "the bad fits left out, and both",
    )
    ap.add_argument("--cache", type=Path, help="pickle of the prepared rooms: read if there, else written")
    a = ap.parse_args()
    torch.set_num_threads(2)
    models = load_cascade() if a.models is None else load_cascade(a.models)
    default = CascadeParams()
    for fixed in a.set:
        name, value = fixed.split("=")
        default = replace(default, **{name: type(getattr(default, name))(value)})
    configs: list[tuple[DoorPooling, float, float, float, float | None]] = []
    for c in filter(None, a.configs.split(",")):
        pooling, threshold, *rest = c.split(":")
        if pooling not in get_args(DoorPooling) or len(rest) > 3:
            ap.error(
                f"--configs {c!r}: use POOLING:THRESHOLD[:DOOR_THRESHOLD[:FURNITURE_THRESHOLD"
                "[:POOLED_DOOR_THRESHOLD]]], pooling "
                f"one of {', '.join(get_args(DoorPooling))}"
            )
        door = float(rest[0]) if rest else default.fused_door_threshold
        furniture = float(rest[1]) if len(rest) > 1 else default.fused_furniture_threshold
        pooled = float(rest[2]) if len(rest) > 2 else default.pooled_door_threshold
        configs.append((cast(DoorPooling, pooling), float(threshold), door, furniture, pooled))
    indices = [10 * k + SPLIT_REMAINDER[a.split] for k in range(a.rooms)]
    mid_room = (
        a.mid_room_prob
        if a.mid_room_prob is not None
        else (WalkEndParams().mid_room_prob if a.vary_ends else None)
    )
    t0 = time.perf_counter()
    if a.cache is not None and a.cache.is_file():
        rooms = pickle.loads(a.cache.read_bytes())
    else:
        with ProcessPoolExecutor(a.workers) as pool:
            rooms = list(
                pool.map(
                    _prepare_room,
                    [
                        (i, a.seed, a.family, a.north_up_std_deg, a.geo_std_m, a.end_weight, mid_room)
                        for i in indices
                    ],
                    chunksize=8,
                )
            )
        if a.cache is not None:
            a.cache.write_bytes(pickle.dumps(rooms))
    print(f"{len(rooms)} {a.split} rooms prepared in {time.perf_counter() - t0:.0f} s", flush=True)
    samples = [s for s, _ in rooms]
    _print_registration_accuracy(rooms)
    if a.registration_only:
        return

    methods: list[tuple[str, object, str]] = [
        (
            f"cascade, doors {p}, interior >= {t:g}"
            + (f", fused doors >= {d:g}" if d != default.fused_door_threshold else "")
            + (f", fused furniture >= {f:g}" if f != default.fused_furniture_threshold else "")
            + (f", pooled doors >= {q:g}" if q != default.pooled_door_threshold else ""),
            cascade_method(
                models,
                replace(
                    default,
                    door_pooling=p,
                    fused_interior_threshold=t,
                    single_network_fused_threshold=t,
                    fused_door_threshold=d,
                    fused_furniture_threshold=f,
                    pooled_door_threshold=q,
                ),
            ),
            models.version,
        )
        for p, t, d, f, q in configs
    ]
    if a.heuristic:
        methods.append(("heuristic", heuristic_method, BASELINE_VERSION))
    print(
        "| method, setting, walks | interior P | R | F1 | doors P | R | F1 | furniture P | R | F1 | IoU |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    )
    margins = [float(v) for v in a.min_margins.split(",") if v]
    settings = [("oracle", None)] + [
        (kind, m) for kind in ("registered", "north-up", "georeferenced") for m in margins
    ]
    for name, method, version in methods:
        for setting, margin in settings:
            for n in WALK_COUNTS:
                if n == 1 and (setting != "oracle" or (name.startswith("cascade") and name != methods[0][0])):
                    continue  # one walk: the same plan in both settings and for every pooling rule
                prepared = [r[(setting, n)] for _, r in rooms]
                if margin is not None:
                    prepared = [_gated(p, margin) for p in prepared]
                    setting_label = f"{setting}, margin >= {margin:g}"
                else:
                    setting_label = setting
                plans = plan_prepared(prepared, method, version)  # type: ignore[arg-type]
                scores = [score_plan(p, s.grid) for p, s in zip(plans, samples, strict=True)]
                label = f"{name}, {'any' if n == 1 else setting_label}, {n}"
                if margin is not None:
                    left = sum(int((~p.fused_mask).sum()) for p in prepared)
                    label += f" ({left} of {sum(p.n_walks - 1 for p in prepared)} walks not fused)"
                print(_row(label, scores), flush=True)
                if a.what_registration_costs and margin is not None and n > 1:
                    oracle = [r[("oracle", n)] for _, r in rooms]
                    for precise, reject, what in WHAT_IFS:
                        what_if = [
                            _what_if(p, o, precise, reject) for p, o in zip(prepared, oracle, strict=True)
                        ]
                        plans = plan_prepared(what_if, method, version)  # type: ignore[arg-type]
                        scores = [score_plan(p, s.grid) for p, s in zip(plans, samples, strict=True)]
                        print(_row(f"{name}, {setting_label}, {n}, {what}", scores), flush=True)
        if name.startswith("cascade"):
            # Reference: one walk at this configuration's fused threshold (a room of two copies of
            # its first walk: the fused map is the walk's, and any pooling of equal rows is the row).
            twins = [_twice(r[("oracle", 1)]) for _, r in rooms]
            twin_plans = plan_prepared(twins, method)  # type: ignore[arg-type]
            scores = [score_plan(p, s.grid) for p, s in zip(twin_plans, samples, strict=True)]
            print(_row(f"{name}, one walk twice (reference), 1", scores), flush=True)
    print(f"total {time.perf_counter() - t0:.0f} s")


def _print_registration_accuracy(rooms: Sequence[tuple[Sample, dict[tuple[str, int], PreparedRoom]]]) -> None:
    """How far each registered walk lies from where it belongs (its oracle position), per setting.

    The error of a walk is the median distance of its samples, in the first walk's frame, from the
    same samples in the oracle setting. Also the share of walks whose margin is under ``MIN_MARGIN``
    (not fused by default) and how many of those were in fact within 0.5 m.
    """
    print(
        "\n| setting | walks per room | walks registered | within 0.25 m | within 0.5 m | within 1 m | median error | not fused (margin < default) | good among not fused |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for setting in SETTINGS[1:]:
        for n in WALK_COUNTS[1:]:
            errs, margins = [], []
            for _, r in rooms:
                o, g = r[("oracle", n)], r[(setting, n)]
                for k in range(1, n):
                    errs.append(_registration_error_m(g.walks_grid[k], g, o, k))
                    margins.append(float(g.walk_registration.margins[k]))
            e, m = np.array(errs), np.array(margins)
            left = m < MIN_MARGIN
            good_left = f"{np.mean(e[left] < 0.5):.1%}" if left.any() else "-"
            print(
                f"| {setting} | {n} | {e.size} | {np.mean(e < 0.25):.1%} | {np.mean(e < 0.5):.1%} | "
                f"{np.mean(e < 1.0):.1%} | {np.median(e):.2f} m | {np.mean(left):.1%} | {good_left} |"
            )
    print(flush=True)


def _gated(p: PreparedRoom, min_margin: float) -> PreparedRoom:
    """A room registered with every walk fused, with the walks under ``min_margin`` left out.

    As :func:`w2m_core.fusion.fuse_walks` with ``min_margin`` does, except that the walks stay
    centred on the union of all walks rather than of the fused ones.
    """
    reg = p.walk_registration
    fused = reg.margins >= min_margin
    fused[0] = True
    return PreparedRoom(
        p.walk_grid,
        p.transform,
        p.idms[fused].max(axis=0),
        walks_grid=p.walks_grid,
        walk_idms=p.idms,
        registration=RoomRegistration(reg.scores, reg.margins, fused),
    )


GOOD_FIT_M = 0.5
"""``--what-registration-costs``: a registered walk within this median distance of its true place is a good fit."""

WHAT_IFS = (
    (True, False, f"good fits put exactly in place (within {GOOD_FIT_M:g} m)"),
    (False, True, f"bad fits left out (beyond {GOOD_FIT_M:g} m)"),
    (True, True, "both"),
)


def _what_if(p: PreparedRoom, oracle: PreparedRoom, precise: bool, reject: bool) -> PreparedRoom:
    """A gated room with its fused walks' registration errors partly taken away (``--what-registration-costs``).

    ``precise``: every fused walk within ``GOOD_FIT_M`` of its true place (the median distance of its
    samples from the same samples in ``oracle``, the room's walks in one frame) is moved exactly
    there; ``reject``: every fused walk beyond it is left out. What remains is what registration
    could still gain by being more precise, or by telling its bad fits apart.
    """
    fused = p.walk_registration.fused.copy()
    walks = list(p.walks_grid)
    idms = np.array(p.idms)
    for k in range(1, len(walks)):
        err = _registration_error_m(walks[k], p, oracle, k)
        if fused[k] and precise and err < GOOD_FIT_M:  # where the oracle has it, in p's grid frame
            truth = oracle.transform.apply_inverse(oracle.walks_grid[k].xy_m)
            walks[k] = Walk(walks[k].t_s, p.transform.apply(truth))
            idms[k] = walk_idm(walks[k], GridParams())
        elif fused[k] and reject and err >= GOOD_FIT_M:
            fused[k] = False
    reg = p.walk_registration
    return PreparedRoom(
        p.walk_grid,
        p.transform,
        idms[fused].max(axis=0),
        walks_grid=(p.walks_grid[0], *walks[1:]),
        walk_idms=idms,
        registration=RoomRegistration(reg.scores, reg.margins, fused),
    )


def _registration_error_m(walk_grid: Walk, p: PreparedRoom, oracle: PreparedRoom, k: int) -> float:
    """Median distance, metres, of walk ``k``'s samples (``walk_grid``, in ``p``'s grid frame) from where
    the oracle (the room's walks in one frame) has them, both taken to the first walk's frame."""
    truth = oracle.transform.apply_inverse(oracle.walks_grid[k].xy_m)
    return float(np.median(np.linalg.norm(truth - p.transform.apply_inverse(walk_grid.xy_m), axis=1)))


def _twice(p: PreparedRoom) -> PreparedRoom:
    """A room of two copies of a prepared walk."""
    return PreparedRoom(
        p.walk_grid,
        p.transform,
        p.idm,
        walks_grid=(p.walk_grid, p.walk_grid),
        walk_idms=np.stack([p.idm, p.idm]),
    )


if __name__ == "__main__":
    main()
