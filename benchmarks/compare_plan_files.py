"""Do two folders of plan GeoJSON files hold the same plans? Every value equal but the confidences.

Run: ``.venv/bin/python benchmarks/compare_plan_files.py BEFORE_DIR AFTER_DIR``.

For showing that a change to how plans are computed (not what) keeps them: ``w2m plan-many`` of one
set of rooms by two checkouts (the older one in a git worktree, run with ``PYTHONPATH`` pointing at
it), then this. Geometry, properties and the set of files must be equal exactly; confidences (float
probabilities, which a different order of summation changes in the last bits) are compared by their
largest difference, printed. Exit status 1 when anything else differs. ``--ignore KEY`` (repeatable)
leaves a property out, e.g. ``model_version`` when two model sets should give the same plans.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def compare(a: Any, b: Any, where: str, out: dict[str, Any], ignore: frozenset[str] = frozenset()) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        a = {k: v for k, v in a.items() if k not in ignore}
        b = {k: v for k, v in b.items() if k not in ignore}
        if a.keys() != b.keys():
            out["differences"].append(f"{where}: keys {sorted(a)} vs {sorted(b)}")
            return
        for k in a:
            compare(a[k], b[k], f"{where}/{k}", out, ignore)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["differences"].append(f"{where}: {len(a)} vs {len(b)} items")
            return
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            compare(x, y, f"{where}[{k}]", out, ignore)
    elif "confidence" in where and isinstance(a, float) and isinstance(b, float):
        out["max_confidence_difference"] = max(out["max_confidence_difference"], abs(a - b))
    elif a != b:
        out["differences"].append(f"{where}: {a!r} vs {b!r}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--ignore", action="append", default=[], help="a property key left out of the comparison")
    a = ap.parse_args()
    ignore = frozenset(a.ignore)
    names_a = {p.name for p in a.before.glob("*.geojson")}
    names_b = {p.name for p in a.after.glob("*.geojson")}
    out: dict[str, Any] = {"differences": [], "max_confidence_difference": 0.0}
    if names_a != names_b:
        out["differences"].append(
            f"files only before: {sorted(names_a - names_b)[:5]}, only after: {sorted(names_b - names_a)[:5]}"
        )
    for name in sorted(names_a & names_b):
        compare(
            json.loads((a.before / name).read_text()),
            json.loads((a.after / name).read_text()),
            name,
            out,
            ignore,
        )
    print(
        f"{len(names_a & names_b)} plans compared; {len(out['differences'])} differences besides confidences; "
        f"largest confidence difference {out['max_confidence_difference']:.3g}"
    )
    for line in out["differences"][:20]:
        print("  " + line)
    sys.exit(1 if out["differences"] else 0)


if __name__ == "__main__":
    main()
