"""Ablation: what the walk's extra maps (ends, dwell, passes) buy the footprint and furniture U-Nets.

Trains one width-16, 3-level U-Net per setting on the training split of a data set (walks and labels
from the shards; inputs built on the fly), same seed, epochs and rooms, and reports the per-cell F1
of the best epoch on the validation split, for all rooms and per walk behaviour:

- ``footprint``: inside / outside from the inverse-distance map alone (the paper's input) or from all
  four maps of :func:`w2m_core.nn.walk_channels`;
- ``furniture``: furniture / free among the true interior cells, from the inverse-distance map and
  the true interior (the paper's input without doors) or with the ends, dwell and passes maps too.

Usage::

    .venv/bin/python benchmarks/ablate_walk_channels.py --data /tmp/v2/complex --stage footprint \\
        --channels paper --epochs 6 --threads 1

Results in docs/benchmarks.md ("Cascade v2: the walk's extra maps").
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from storage.datasets import iter_split
from w2m_core.nn import UNet, walk_channels
from w2m_core.synth.dataset import Sample
from w2m_core.training import TrainParams, train_unet, unet_logits
from w2m_core.types import Cell


def _inputs(samples: list[Sample], stage: str, channels: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, mask) arrays of a stage: inputs (N, C, n, n), targets (N, n, n), scored cells (N, n, n)."""
    xs, ys, ms = [], [], []
    for s in samples:
        maps = walk_channels(s.walks[0])
        if channels == "paper":
            maps = maps[:1]
        cells = s.grid.cells
        if stage == "footprint":
            xs.append(maps)
            ys.append((cells != Cell.OUT).astype(np.int64))
            ms.append(np.ones(cells.shape, bool))
        else:
            interior = (cells != Cell.OUT).astype(np.float32)
            xs.append(np.concatenate([maps, interior[None]]))
            ys.append((cells == Cell.FURN).astype(np.int64))
            ms.append(cells != Cell.OUT)
    return np.stack(xs).astype(np.float32), np.stack(ys), np.stack(ms)


def _f1(pred: np.ndarray, truth: np.ndarray) -> float:
    tp = float(np.sum(pred & truth))
    return 2 * tp / max(float(pred.sum() + truth.sum()), 1.0)


def main() -> None:
    """Train one setting and print its validation F1, overall and per behaviour, as JSON."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--stage", choices=("footprint", "furniture"), required=True)
    ap.add_argument("--channels", choices=("paper", "all"), required=True)
    ap.add_argument("--epochs", type=int, default=6)
    ap.add_argument("--n-train", type=int, default=4000)
    ap.add_argument("--n-val", type=int, default=500)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    t0 = time.perf_counter()
    train = list(iter_split(args.data, "train", args.n_train))
    val = list(iter_split(args.data, "val", args.n_val))
    x, y, m = _inputs(train, args.stage, args.channels)
    vx, vy, vm = _inputs(val, args.stage, args.channels)
    model = UNet(x.shape[1], 2, width=16, levels=3)
    params = TrainParams(epochs=args.epochs, seed=args.seed)
    mask = None if args.stage == "footprint" else m
    val_mask = None if args.stage == "footprint" else vm
    history = train_unet(model, x, y, vx, vy, params, mask=mask, val_mask=val_mask, log=print)
    pred = unet_logits(model, vx).argmax(dim=1).numpy().astype(bool)
    truth = vy.astype(bool)
    out = {
        "stage": args.stage,
        "channels": args.channels,
        "epochs": args.epochs,
        "n_train": len(train),
        "n_val": len(val),
        "val_f1": _f1(pred & vm, truth & vm),
        "seconds": round(time.perf_counter() - t0, 1),
        "best_epoch": int(np.argmax([h["val_f1"] for h in history])) + 1,
    }
    for b in ("tour", "visits", "wander"):
        k = np.array([s.behaviours[0] == b for s in val])
        out[f"val_f1_{b}"] = _f1(pred[k] & vm[k], truth[k] & vm[k]) if k.any() else None
        out[f"n_{b}"] = int(k.sum())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
