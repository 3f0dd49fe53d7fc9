"""Plan generated rooms and dump what the cascade decided (labels, probabilities, confidences, areas).

Run it on two commits and compare the dumps to show a change left plans alone:

    git worktree add /tmp/base BASE
    PYTHONPATH=/tmp/base .venv/bin/python benchmarks/dump_plan_grids.py /tmp/old.npz
    .venv/bin/python benchmarks/dump_plan_grids.py /tmp/new.npz
    .venv/bin/python benchmarks/dump_plan_grids.py --compare /tmp/old.npz /tmp/new.npz

40 rooms of the complex family (seed 11), each with one walk and with three walks (fused).
"""

from __future__ import annotations

import argparse

import numpy as np


def dump(path: str, n_rooms: int) -> None:
    from flows.methods import select_method
    from w2m_core.pipeline import plan_walks
    from w2m_core.synth.dataset import SampleSpec, make_sample_with_long_walks

    method, version = select_method("cascade")
    out: dict[str, np.ndarray] = {}
    for k in range(n_rooms):
        for n_walks in (1, 3):
            spec = SampleSpec(family="complex", seed=11, walks_per_room=n_walks)
            p = plan_walks(list(make_sample_with_long_walks(k, spec, 10.0).walks), method, version)
            key = f"{k}-{n_walks}"
            out[f"{key}-cells"], out[f"{key}-h"], out[f"{key}-v"] = p.grid.cells, p.grid.seg_h, p.grid.seg_v
            if p.confidence is not None:
                out[f"{key}-conf"] = np.stack([p.confidence.interior_prob, p.confidence.furniture_prob])
            out[f"{key}-doors"] = np.array(p.door_confidences)
            out[f"{key}-area"] = np.array([p.footprint.area, p.furniture.area])
    np.savez(path, **out)


def compare(old_path: str, new_path: str) -> None:
    a, b = np.load(old_path), np.load(new_path)
    if set(a.files) != set(b.files):
        raise SystemExit("the dumps hold different plans")
    labels = [k for k in a.files if a[k].dtype.kind in "iub"]
    changed = [k for k in labels if not np.array_equal(a[k], b[k])]
    worst = max(
        (float(np.max(np.abs(a[k] - b[k]))) for k in a.files if k not in labels and a[k].size), default=0.0
    )
    n = len({k.rsplit("-", 1)[0] for k in a.files})
    print(
        f"{n} plans; label arrays changed: {len(changed)} {changed[:5]}; max |difference| of the floats: {worst:.3g}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--compare", action="store_true")
    ap.add_argument("--rooms", type=int, default=40)
    args = ap.parse_args()
    if args.compare:
        compare(*args.paths)
    else:
        dump(args.paths[0], args.rooms)


if __name__ == "__main__":
    main()
