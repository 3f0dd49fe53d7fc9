"""Fingerprints of what walk2map produces, to show a restructuring changed no behaviour.

Runs the public commands of one checkout and hashes what they write:

- ``w2m data make`` for each data-set family (the generators: every array of every shard, hashed
  after loading, so the zip timestamps do not count);
- ``w2m plan-many`` on the test rooms of each of those sets (walk CSVs written from the shards),
  one hash over every plan GeoJSON, plus the ``failed.json`` of skipped rooms;
- ``w2m demo`` into a fresh SQLite database and blob store, then ``w2m plans export`` of every room
  (fused walks, phone logs through PDR, the database round trip).

Usage (from the checkout to fingerprint; ``PYTHONPATH`` may point at another checkout)::

    .venv/bin/python benchmarks/hash_plans.py --work /tmp/hash-after [--rooms 200]

It prints one ``name sha256`` line per output and a last ``all`` line over them all. Two checkouts
behave the same on these inputs exactly when their lines are equal.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

_CLI = "import sys; from flows.cli import main; main(sys.argv[1:])"
_SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "ilc-site1"

# (name, family, seed, noise); each set has ten test rooms per hundred
SETS = (
    ("complex", "complex", 0, "simulated"),
    ("simple", "simple", 1, "simulated"),
    ("measured", "complex", 2, "measured"),
    ("real", "real", 3, "simulated"),
)


def w2m(*args: str, env: dict[str, str] | None = None) -> str:
    """Run the ``w2m`` command line of the checkout on ``sys.path``; its stdout."""
    out = subprocess.run(
        [sys.executable, "-c", _CLI, *args],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
    )
    if out.returncode != 0:
        raise SystemExit(f"w2m {' '.join(args)} exited {out.returncode}:\n{out.stderr}")
    return out.stdout


def hash_shards(folder: Path) -> str:
    """One sha256 over every array of every shard of a data set, in split, file and key order."""
    h = hashlib.sha256()
    for shard in sorted(folder.glob("*/shard-*.npz")):
        h.update(str(shard.relative_to(folder)).encode())
        with np.load(shard, allow_pickle=False) as z:
            for key in sorted(z.files):
                a = z[key]
                h.update(key.encode() + str(a.dtype).encode() + str(a.shape).encode())
                h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def write_test_walks(folder: Path, rooms_dir: Path, n_rooms: int) -> int:
    """Write the first ``n_rooms`` test rooms' walks as ``rooms_dir/<index>.csv``; how many."""
    k = 0
    for shard in sorted((folder / "test").glob("shard-*.npz")):
        with np.load(shard, allow_pickle=False) as z:
            index, off, t, xy = z["index"], z["walk_offsets"], z["walk_t_s"], z["walk_xy_m"]
            w = z["idm"].shape[1]
        for b, room in enumerate(index):
            if k >= n_rooms:
                return k
            lo, hi = off[b * w], off[b * w + 1]  # the room's first walk
            with open(rooms_dir / f"room-{int(room):06d}.csv", "w", newline="") as f:
                out = csv.writer(f)
                out.writerow(["t_s", "x_m", "y_m"])
                out.writerows(
                    (repr(float(t[q])), repr(float(xy[q, 0])), repr(float(xy[q, 1]))) for q in range(lo, hi)
                )
            k += 1
    return k


def hash_files(files: list[Path], root: Path) -> str:
    """One sha256 over the files' names (relative to ``root``) and bytes."""
    h = hashlib.sha256()
    for p in sorted(files):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def main() -> None:
    """Make the data sets, plan their test rooms, run the demo, and print the hashes."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, required=True, help="scratch folder (emptied first)")
    ap.add_argument("--rooms", type=int, default=200, help="test rooms planned per data set")
    args = ap.parse_args()
    work: Path = args.work
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    lines: list[tuple[str, str]] = []
    for name, family, seed, noise in SETS:
        if family == "real" and not _SHARED.is_dir():
            print(f"# {name}: skipped, no {_SHARED}", file=sys.stderr)
            continue
        data = work / "data" / name
        n = 10 * args.rooms if family != "real" else 4 * args.rooms
        w2m(
            "data",
            "make",
            "--family",
            family,
            "--n",
            str(n),
            "--seed",
            str(seed),
            "--noise",
            noise,
            "--out",
            str(data),
        )
        lines.append((f"data-{name}", hash_shards(data)))
        rooms = work / "rooms" / name
        rooms.mkdir(parents=True)
        k = write_test_walks(data, rooms, args.rooms)
        out = work / "plans" / name
        w2m("plan-many", str(rooms), "--out", str(out))
        files = sorted(out.glob("*.geojson")) + sorted(out.glob("failed.json"))
        lines.append((f"plan-many-{name}-{k}-rooms", hash_files(files, out)))
    demo = work / "demo"
    demo.mkdir(parents=True, exist_ok=True)
    env = {"W2M_DATABASE_URL": f"sqlite:///{demo / 'w2m.db'}", "W2M_BLOB_ROOT": str(demo / "blobs")}
    w2m("demo", "--out", str(demo), env=env)
    exports = demo / "exports"
    exports.mkdir()
    for room in sorted(p.name for p in (demo / "inbox").iterdir() if p.is_dir()):
        w2m("plans", "export", room, "--out", str(exports / f"{room}.geojson"), env=env)
    lines.append(("demo-exports", hash_files(sorted(exports.glob("*.geojson")), exports)))
    for name, digest in lines:
        print(f"{name} {digest}")
    print("all", hashlib.sha256(json.dumps(lines).encode()).hexdigest())


if __name__ == "__main__":
    main()
