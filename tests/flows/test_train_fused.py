"""The fused-footprint training stage, a few real steps on tiny data."""

import json
from pathlib import Path

import numpy as np
import torch

from flows.train import FUSED_FILE, TrainBudget, calibrate_fused, fused_arrays, train_fused_footprint
from w2m_core.nn import UNet


def test_fused_arrays_are_deterministic_and_labelled() -> None:
    budget = TrainBudget(n_fused=4)
    x, y = fused_arrays(budget, "val", 3, workers=1)
    x2, y2 = fused_arrays(budget, "val", 3, workers=2)
    assert x.shape == (3, 1, 64, 64) and y.shape == (3, 64, 64)
    assert np.array_equal(x, x2) and np.array_equal(y, y2)
    assert set(np.unique(y)) == {0, 1} and float(x.max()) == 1.0


def test_the_stage_fine_tunes_the_footprint_network_and_calibrates_it(tmp_path: Path) -> None:
    torch.manual_seed(0)
    base = UNet(1, 2, width=4)
    torch.save(base.state_dict(), tmp_path / "footprint.pt")
    budget = TrainBudget(width=4, n_fused=8, n_fused_val=4, fused_epochs=1)
    train_fused_footprint(tmp_path, tmp_path, budget, lambda _: None)
    tuned = torch.load(tmp_path / FUSED_FILE, weights_only=True)
    assert any(not torch.equal(tuned[k], v) for k, v in base.state_dict().items())  # it trained
    history = json.loads((tmp_path / "footprint_fused.history.json").read_text())
    assert len(history["main"]) == 1 and np.isfinite(history["main"][0]["train_loss"])
    _, t, ece = calibrate_fused(tmp_path, budget, lambda _: None)
    assert 0.0 < t < 100.0 and 0.0 <= ece["after"] <= 1.0 and ece["n"] > 0
