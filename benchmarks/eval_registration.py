"""How often does walk registration find the right pose? Pairs of simulated walks of one room.

Run: ``.venv/bin/python benchmarks/eval_registration.py [--rooms 40]``: for each ``complex`` room (seed
5) two walks are simulated; the second is moved to a random frame and registered back onto the first by
:func:`w2m_core.fusion.fuse_walks`; the error is the median distance of its registered samples from
their true positions.
"""

from __future__ import annotations

import argparse

import numpy as np

from w2m_core.fusion import fuse_walks
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.types import Walk


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=40)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    errs = []
    for k in range(a.rooms):
        s = make_sample(k, SampleSpec(seed=5, walks_per_room=2))
        th = rng.uniform(-np.pi, np.pi)
        r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        moved = Walk(s.walks[1].t_s, s.walks[1].xy_m @ r.T + rng.uniform(-50, 50, 2))
        f = fuse_walks([s.walks[0], moved])
        back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
        errs.append(float(np.median(np.linalg.norm(back - s.walks[1].xy_m, axis=1))))
    e = np.array(errs)
    print(
        f"{a.rooms} pairs: median error {np.median(e):.3f} m; within 0.5 m: {np.mean(e < 0.5):.1%}; "
        f"worst {e.max():.2f} m"
    )


if __name__ == "__main__":
    main()
