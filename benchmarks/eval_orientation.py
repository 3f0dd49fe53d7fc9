"""How well the walk's dominant orientation finds its room's axes (cascade v2 target: 95 % within 5 degrees).

The rooms of a data set are axis-aligned in the grid frame and their walks are stored in it, so the
error of :func:`w2m_core.grid.dominant_orientation_rad` on a walk is its angle to the nearest multiple
of 90 degrees. Reports, for the test split's first walks, the share within 2, 5 and 10 degrees, the
median and the 90th percentile, for all rooms and per walk behaviour.

Usage::

    .venv/bin/python benchmarks/eval_orientation.py /tmp/v2/complex /tmp/v2/measured /tmp/v2/real

Results in docs/benchmarks.md ("Cascade v2: the test bench").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from storage.datasets import iter_split
from w2m_core.grid import dominant_orientation_rad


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
    args = ap.parse_args()
    for root in args.data:
        errs, behaviours = [], []
        for s in iter_split(root, args.split, args.n):
            a = np.degrees(dominant_orientation_rad(s.walks[0].xy_m))
            errs.append(abs((a + 45.0) % 90.0 - 45.0))
            behaviours.append(s.behaviours[0] if s.behaviours else "unknown")
        e, b = np.array(errs), np.array(behaviours)
        print(f"\n{root} [{args.split}]\n")
        print("| walks | rooms | within 2° | within 5° | within 10° | median ° | 90th pct ° |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        print(_row("all", e))
        for name in ("tour", "visits", "wander"):
            print(_row(name, e[b == name]))


if __name__ == "__main__":
    main()
