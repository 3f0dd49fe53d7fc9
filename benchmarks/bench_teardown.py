"""How long a process takes to end after its last line: ``import torch`` and ``w2m plan``, with and without fast exit.

Run: ``.venv/bin/python benchmarks/bench_teardown.py [--repeats 5]``.

Each command runs in a fresh interpreter that prints the wall clock as its last act; the parent takes
the time from that print to the process's end (the interpreter's teardown: unloading PyTorch and
every other module) and the whole command's wall time; medians of ``--repeats``, the three commands
interleaved. ``w2m plan`` plans one generated room (``bench_throughput.make_rooms``) through typer's
``app`` (the interpreter tears down as before) and through ``flows.cli.main`` as the console script
calls it (``FAST_EXIT_COMMANDS``: ``os._exit`` once the command has returned).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_throughput import make_rooms

_PLAN = "import sys, time\nsys.argv = ['w2m', 'plan', {walk!r}, '--out', {out!r}]\n"
_STAMP = "print(time.time(), file=sys.stderr, flush=True)"


def commands(walk: Path, out: Path) -> dict[str, str]:
    """The three commands, each stamping the wall clock on stderr when its work is done."""
    plan = _PLAN.format(walk=str(walk), out=str(out))
    return {
        'python -c "import torch"': f"import sys, time\nimport torch\n{_STAMP}",
        "w2m plan, interpreter teardown (typer's app)": (
            f"{plan}from flows.cli import app\ntry:\n    app(sys.argv[1:])\nexcept SystemExit:\n    pass\n{_STAMP}"
        ),
        # main() ends the process itself: the stamp goes into a log handler that main flushes
        "w2m plan, fast exit (flows.cli.main)": (
            f"{plan}import logging\nfrom flows.cli import main\n"
            "class Stamp(logging.Handler):\n"
            "    def flush(self):\n"
            "        print(time.time(), file=sys.stderr, flush=True)\n"
            "logging.getLogger('w2m-teardown').addHandler(Stamp())\nmain()"
        ),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = make_rooms(Path(tmp) / "rooms", 1)
        walk = next(root.iterdir()) / "walk.csv"
        cmds = commands(walk, Path(tmp) / "plan.geojson")
        ends: dict[str, list[float]] = {k: [] for k in cmds}
        walls: dict[str, list[float]] = {k: [] for k in cmds}
        for _ in range(a.repeats):
            for name, code in cmds.items():
                t0 = time.time()
                res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
                t1 = time.time()
                stamp = float(res.stderr.strip().splitlines()[-1])
                ends[name].append(t1 - stamp)
                walls[name].append(t1 - t0)
    print(f"| command | teardown s | wall s |  (medians of {a.repeats})")
    print("|---|---:|---:|")
    for name in cmds:
        print(f"| {name} | {statistics.median(ends[name]):.3f} | {statistics.median(walls[name]):.3f} |")


if __name__ == "__main__":
    main()
