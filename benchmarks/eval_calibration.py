"""Expected calibration error of the shipped cascade's probabilities on a held-out split.

Run: ``.venv/bin/python benchmarks/eval_calibration.py [--data data/complex] [--split test] [--n 500]``.
Interior: every cell within 1.5 m of the walk (cells far from it are trivially outside); furniture:
the true interior cells, with the true interior and doors as the stage's input; doors: the nodes of
the boundary loops of the predicted footprints. Temperatures are those of the model card (fitted on
the validation split); the ECE uses 15 equal-width bins.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from storage.datasets import load_arrays
from storage.models import load_cascade
from w2m_core.training import expected_calibration_error, gcn_logits, unet_logits
from w2m_core.training import furniture_arrays as _furniture_arrays
from w2m_core.training import near_walk as _near_walk
from w2m_core.training import predicted_door_graphs as _predicted_graphs
from w2m_core.types import Cell


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="data/complex")
    ap.add_argument("--split", default="test")
    ap.add_argument("--n", type=int, default=500)
    a = ap.parse_args()
    torch.set_num_threads(2)
    m = load_cascade()
    d = load_arrays(Path(a.data), a.split, a.n)  # type: ignore[arg-type]
    t = m.temperatures
    near = torch.from_numpy(_near_walk(d["idm"]))
    lg = unet_logits(m.footprint, d["idm"][:, None].astype(np.float32)).permute(0, 2, 3, 1)[near]
    y_in = torch.from_numpy((d["cells"] != Cell.OUT).astype(np.int64))[near]
    x3, y3, m3 = _furniture_arrays(d)
    mm = torch.from_numpy(m3)
    lg3 = unet_logits(m.furniture, x3).permute(0, 2, 3, 1)[mm]
    graphs = _predicted_graphs(d, m.footprint, a.n)
    lgd = gcn_logits(m.doors, graphs)
    yd = torch.cat([g.y for g in graphs])
    print("| stage | items | ECE raw | ECE calibrated (T) |\n|---|---:|---:|---:|")
    for name, logit, yy in (
        ("interior", lg, y_in),
        ("furniture", lg3, torch.from_numpy(y3)[mm]),
        ("doors", lgd, yd),
    ):
        raw = expected_calibration_error(torch.softmax(logit, 1)[:, 1].numpy(), yy.numpy())
        cal = expected_calibration_error(torch.softmax(logit / t[name], 1)[:, 1].numpy(), yy.numpy())
        print(f"| {name} | {yy.numel()} | {raw:.4f} | {cal:.4f} (T = {t[name]:.3f}) |")


if __name__ == "__main__":
    main()
