"""Throughput of planning many rooms with the cascade: batched against one room per call.

Run: ``.venv/bin/python benchmarks/bench_plan_many.py [--rooms 64] [--repeats 3] [--batch 32]``.
Each mode runs in its own subprocess (so its peak memory, ru_maxrss, is its own) on the same
generated rooms; the median rooms/s of ``--repeats`` runs and the ratio are printed.
Needs the shipped models (``make train``), or ``--models DIR``.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _child(rooms: int, batch: int, models: str, repeats: int) -> None:
    import torch

    from storage.models import DEFAULT_MODEL_DIR, load_cascade
    from w2m_core.cascade import cascade_method
    from w2m_core.pipeline import plan_many
    from w2m_core.synth.dataset import SampleSpec, make_sample

    torch.set_num_threads(2)
    walks = [[make_sample(k, SampleSpec(seed=99)).walks[0]] for k in range(rooms)]
    m = load_cascade(Path(models) if models else DEFAULT_MODEL_DIR)
    method = cascade_method(m, batch_size=batch)
    plan_many(walks[:2], method, m.version)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        if batch == 1:
            for w in walks:
                plan_many([w], method, m.version)
        else:
            plan_many(walks, method, m.version)
        times.append(time.perf_counter() - t0)
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"times": times, "rss_mb": rss_mb}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rooms", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--models", default="")
    ap.add_argument("--child", nargs=2, type=int)
    a = ap.parse_args()
    if a.child:
        _child(a.child[0], a.child[1], a.models, a.repeats)
        return
    res = {}
    for batch in (1, a.batch):
        cmd = [
            sys.executable,
            __file__,
            "--child",
            str(a.rooms),
            str(batch),
            "--repeats",
            str(a.repeats),
            "--models",
            a.models,
        ]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
        r = json.loads(out)
        rate = a.rooms / statistics.median(r["times"])
        res[batch] = rate
        print(
            f"batch {batch:>3}: median {rate:.1f} rooms/s over {a.repeats} runs of {a.rooms} rooms "
            f"(runs {', '.join(f'{t:.2f}' for t in r['times'])} s), peak RSS {r['rss_mb']:.0f} MB"
        )
    print(f"batched / one-by-one: {res[a.batch] / res[1]:.2f}x")


if __name__ == "__main__":
    main()
