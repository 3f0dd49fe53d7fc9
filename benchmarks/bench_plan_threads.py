"""How many planning threads, and how many torch threads each: the choice of ``flows.batches``.

Run: ``.venv/bin/python benchmarks/bench_plan_threads.py [--rooms 400] [--repeats 3]``.

The same prepared rooms (complex family, seed 99, one walk each, read and aligned once) are planned
in batches of 32 with the shipped cascade, in one process: by one thread whose networks use the
machine's cores, and by two or three threads (``flows.batches.map_batches``) with torch's intra-op
threads set to one or two each. Prints the median rooms/s of each setting over ``--repeats`` runs,
each setting in its own fresh process (so one does not inherit another's allocator state).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time


def _child(rooms: int, workers: int, torch_threads: int, repeats: int) -> None:
    import torch

    torch.set_num_threads(torch_threads)
    from flows.batches import map_batches
    from flows.methods import select_method
    from w2m_core.errors import W2MError
    from w2m_core.pipeline import plan_prepared, prepare_walks
    from w2m_core.synth.dataset import SampleSpec, make_sample

    method, version = select_method("cascade")
    prepared = []
    for k in range(rooms):
        try:
            prepared.append(prepare_walks([make_sample(k, SampleSpec(family="complex", seed=99)).walks[0]]))
        except W2MError:
            continue
    batches = [prepared[k : k + 32] for k in range(0, len(prepared), 32)]
    plan_prepared(batches[0], method, version)  # warm-up
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in map_batches(lambda b: plan_prepared(b, method, version), batches, workers):
            pass
        rates.append(len(prepared) / (time.perf_counter() - t0))
    print(json.dumps({"rooms": len(prepared), "rates": rates}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--child", nargs=2, type=int)
    a = ap.parse_args()
    if a.child:
        _child(a.rooms, a.child[0], a.child[1], a.repeats)
        return
    for workers, torch_threads in ((1, 2), (2, 1), (2, 2), (3, 1)):
        cmd = [sys.executable, __file__, "--rooms", str(a.rooms), "--repeats", str(a.repeats)]
        out = subprocess.run(
            [*cmd, "--child", str(workers), str(torch_threads)], check=True, capture_output=True, text=True
        )
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(
            f"{workers} planning thread(s), torch threads {torch_threads} each: median "
            f"{statistics.median(r['rates']):.1f} rooms/s over {a.repeats} runs of {r['rooms']} rooms "
            f"({', '.join(f'{x:.1f}' for x in r['rates'])})",
            flush=True,
        )


if __name__ == "__main__":
    main()
