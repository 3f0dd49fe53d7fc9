"""Command line: ``python -m benchmarks.independent --n N --seed S --out DIR [options]``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .generate import generate_room
from .writing import manifest_entry, write_manifest, write_room


def main(argv: list[str] | None = None) -> int:
    """Generate a data set of rooms and walks.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.independent",
        description="Independent rooms + walks generator for testing walk2map.",
    )
    parser.add_argument("--n", type=int, required=True, help="number of rooms")
    parser.add_argument("--seed", type=int, required=True, help="data-set seed")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--first", type=int, default=0, help="index of the first room (default 0)")
    parser.add_argument(
        "--off-door-prob",
        type=float,
        default=0.0,
        help="probability, per walk end, of starting/ending on the free floor instead of a door",
    )
    parser.add_argument("--odometry", action="store_true", help="write the walks with odometry-like errors")
    args = parser.parse_args(argv)
    if args.n < 0 or not 0.0 <= args.off_door_prob <= 1.0:
        parser.error("--n must be >= 0 and --off-door-prob within [0, 1]")
    start = time.perf_counter()
    entries = []
    for k in range(args.first, args.first + args.n):
        room = generate_room(args.seed, k, args.off_door_prob, args.odometry)
        write_room(args.out, room, args.seed)
        entries.append(manifest_entry(room))
    options = {
        "n": args.n,
        "first": args.first,
        "seed": args.seed,
        "off_door_prob": args.off_door_prob,
        "odometry": bool(args.odometry),
    }
    write_manifest(args.out, options, entries)
    elapsed_s = time.perf_counter() - start
    print(f"{args.n} rooms written to {args.out} in {elapsed_s:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
