"""Walls where walls are: the cascade's footprint with and without :func:`straighten_walls`.

For the first ``--n`` rooms of a split, the shipped cascade's footprint stage (one walk: calibrated
interior probability >= 0.5, then :func:`w2m_core.postprocess.regularise_footprint`, as in
:func:`w2m_core.cascade.run_cascade` with default parameters; checked against ``run_cascade`` on the
first batch) gives the interior; :func:`w2m_core.postprocess.straighten_walls` is applied on top for
each ``min_run_cells`` of ``--min-runs``, the walked cells (within half a cell of the walk, as the
cascade's wall snapping reads them) kept inside unless ``--no-keep``. Against the truth
(``Sample.grid.cells != 0``) it prints footprint IoU (mean over rooms), interior F1 with the paper's
0.25 m tolerance and with none (F1 of the mean precision and mean recall, as in
:func:`w2m_core.metrics.aggregate_scores`), and corners per room, overall and per walk behaviour.
The walk and the truth share the true frame, so no orientation error enters.

Usage::

    .venv/bin/w2m data make --family complex --n 3000 --seed 0 --out /tmp/straight/complex
    .venv/bin/python benchmarks/eval_straighten.py --data /tmp/straight/complex --split test --n 300 \\
        --models w2m_core/weights/cascade-v1
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from numpy.typing import NDArray

from storage.datasets import iter_split
from storage.models import load_cascade
from w2m_core.cascade import CascadeModels, run_cascade
from w2m_core.metrics import cell_precision_recall, f1_from_averages, mask_iou
from w2m_core.params import GridParams
from w2m_core.postprocess import (
    FootprintRegParams,
    StraightenParams,
    corner_count,
    regularise_footprint,
    straighten_walls,
)
from w2m_core.types import Cell


@torch.no_grad()
def footprints(models: CascadeModels, idm: NDArray[np.float32]) -> list[NDArray[np.bool_]]:
    """The cascade's regularised interior of each one-walk room, (B, n, n) maps in."""
    models.eval()
    logits = models.footprint(torch.from_numpy(idm[:, None]))
    p_in = torch.softmax(logits / models.temperatures["interior"], dim=1)[:, 1].numpy()
    out = []
    for b in range(idm.shape[0]):
        predicted = p_in[b] >= 0.5
        if not predicted.any():
            predicted = idm[b] > 0
        out.append(regularise_footprint(predicted, FootprintRegParams()))
    return out


def _row(name: str, rows: list[tuple[float, float, float, float, float, int]]) -> str:
    a = np.array(rows, dtype=np.float64)
    iou = np.nanmean(a[:, 0])
    f1_tol = f1_from_averages(float(np.nanmean(a[:, 1])), float(np.nanmean(a[:, 2])))
    f1_exact = f1_from_averages(float(np.nanmean(a[:, 3])), float(np.nanmean(a[:, 4])))
    return f"| {name} | {len(rows)} | {iou:.4f} | {f1_tol:.4f} | {f1_exact:.4f} | {a[:, 5].mean():.1f} |"


def main() -> None:
    """Print one table per behaviour group (all rooms first)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--min-runs", default="2,3,4")
    ap.add_argument("--no-keep", action="store_true", help="do not keep the walked cells inside")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--models", type=Path, default=None, help="model folder (default: the shipped one)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    grid = GridParams()
    models = load_cascade() if args.models is None else load_cascade(args.models)
    samples = list(iter_split(args.data, args.split, args.n))
    idm = np.stack([s.idm[0] for s in samples]).astype(np.float32)
    interiors: list[NDArray[np.bool_]] = []
    for k in range(0, len(samples), args.batch):
        interiors.extend(footprints(models, idm[k : k + args.batch]))
    check = run_cascade(models, idm[: min(8, len(samples))])
    for (plan, _), mine in zip(check, interiors, strict=False):
        assert np.array_equal(plan.cells != Cell.OUT, mine), "footprint stage differs from run_cascade"

    configs = ["cascade"] + [f"straighten {r}" for r in args.min_runs.split(",")]
    # per config, per group: (iou, precision, recall at 0.25 m, precision, recall exact, corners)
    table: dict[str, dict[str, list[tuple[float, float, float, float, float, int]]]] = {
        c: defaultdict(list) for c in configs
    }
    walked_level = 1.0 - 0.5 * grid.cell_size_m / grid.idm_cutoff_m
    for s, x, interior in zip(samples, idm, interiors, strict=True):
        truth = s.grid.cells != Cell.OUT
        keep = None if args.no_keep else x >= walked_level
        groups = ["all", s.behaviours[0] if s.behaviours else "unknown"]
        for c in configs:
            if c == "cascade":
                pred = interior
            else:
                pred = straighten_walls(interior, StraightenParams(min_run_cells=int(c.split()[1])), keep)
            pt, rt = cell_precision_recall(pred, truth, grid.cell_size_m, 0.25)
            pe, re = cell_precision_recall(pred, truth, grid.cell_size_m, 0.0)
            row = (mask_iou(pred, truth), pt, rt, pe, re, corner_count(pred))
            for g in groups:
                table[c][g].append(row)

    keep_note = "walked cells not kept" if args.no_keep else "walked cells kept"
    print(f"{args.data} [{args.split}], {len(samples)} rooms, models {models.version}, {keep_note}; ", end="")
    print("truth corners/room: ", end="")
    print(f"{np.mean([corner_count(s.grid.cells != Cell.OUT) for s in samples]):.1f}\n")
    for g in sorted(table["cascade"], key=lambda g: (g != "all", g)):
        print(f"**{g}**\n")
        print("| footprint | rooms | IoU | interior F1 (0.25 m) | interior F1 (exact) | corners/room |")
        print("|---|---:|---:|---:|---:|---:|")
        for c in configs:
            print(_row(c, table[c][g]))
        print(flush=True)


if __name__ == "__main__":
    main()
