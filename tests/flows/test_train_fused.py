"""The fused-footprint training stage, a few real steps on tiny data."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from flows.train import (
    DOORS_FUSED_FILE,
    FUSED_FILE,
    TrainBudget,
    calibrate_fused,
    calibrate_fused_doors,
    fused_arrays,
    fused_door_rooms,
    train_fused_doors,
    train_fused_footprint,
)
from w2m_core.errors import InvalidInputError
from w2m_core.nn import N_WALK_CHANNELS, DoorGCN, UNet, n_walks_node_features


@pytest.mark.parametrize("walk_channels", [False, True])
def test_fused_arrays_are_deterministic_and_labelled(walk_channels: bool) -> None:
    budget = TrainBudget(n_fused=4, walk_channels=walk_channels)
    x, y = fused_arrays(budget, "val", 3, workers=1)
    x2, y2 = fused_arrays(budget, "val", 3, workers=2)
    c = N_WALK_CHANNELS if walk_channels else 1
    assert x.shape == (3, c, 64, 64) and y.shape == (3, 64, 64)
    assert np.array_equal(x, x2) and np.array_equal(y, y2)
    assert set(np.unique(y)) == {0, 1} and float(x[:, 0].max()) == 1.0
    assert float(x.min()) >= 0.0 and float(x.max()) <= 1.0
    if walk_channels:  # every room has walk ends and passes somewhere on its grid
        assert all(float(x[b, 1].max()) > 0.5 and float(x[b, 3].max()) > 0 for b in range(3))


def test_the_stage_fine_tunes_the_footprint_network_and_calibrates_it(tmp_path: Path) -> None:
    torch.manual_seed(0)
    base = UNet(1, 2, width=4)
    torch.save(base.state_dict(), tmp_path / "footprint.pt")
    budget = TrainBudget(width=4, n_fused=8, n_fused_val=4, fused_epochs=1, walk_channels=False)
    train_fused_footprint(tmp_path, tmp_path, budget, lambda _: None)
    tuned = torch.load(tmp_path / FUSED_FILE, weights_only=True)
    assert any(not torch.equal(tuned[k], v) for k, v in base.state_dict().items())  # it trained
    history = json.loads((tmp_path / "footprint_fused.history.json").read_text())
    assert len(history["main"]) == 1 and np.isfinite(history["main"][0]["train_loss"])
    _, t, ece = calibrate_fused(tmp_path, budget, lambda _: None)
    assert 0.0 < t < 100.0 and 0.0 <= ece["after"] <= 1.0 and ece["n"] > 0


def test_the_stage_refuses_a_footprint_network_of_other_inputs(tmp_path: Path) -> None:
    """A paper-input footprint network cannot be fine-tuned on the walk channels, nor the other way round."""
    torch.save(UNet(1, 2, width=4).state_dict(), tmp_path / "footprint.pt")
    with pytest.raises(InvalidInputError, match="reads 1 input map"):
        train_fused_footprint(tmp_path, tmp_path, TrainBudget(width=4, n_fused=8), lambda _: None)


def test_the_stage_fine_tunes_a_walk_channel_network_on_fused_channels(tmp_path: Path) -> None:
    """Cascade v2: the fused network reads the four fused walk channels; it trains, calibrates, loads."""
    torch.manual_seed(0)
    base = UNet(N_WALK_CHANNELS, 2, width=4)
    torch.save(base.state_dict(), tmp_path / "footprint.pt")
    budget = TrainBudget(width=4, n_fused=6, n_fused_val=3, fused_epochs=1)
    vx, vy = train_fused_footprint(tmp_path, tmp_path, budget, lambda _: None)
    assert vx.shape == (3, N_WALK_CHANNELS, 64, 64) and vy.shape == (3, 64, 64)
    tuned = torch.load(tmp_path / FUSED_FILE, weights_only=True)
    assert any(not torch.equal(tuned[k], v) for k, v in base.state_dict().items())  # it trained
    fp, t, ece = calibrate_fused(tmp_path, budget, lambda _: None, (vx, vy))
    assert fp.in_channels == N_WALK_CHANNELS and 0.0 < t < 100.0 and ece["n"] > 0
    with pytest.raises(InvalidInputError, match="walk channels"):
        train_fused_doors(tmp_path, tmp_path, budget, lambda _: None)


def test_fused_door_rooms_are_deterministic_and_skip_the_footprint_rooms() -> None:
    budget = TrainBudget()
    one = fused_door_rooms(budget, "val", 2, skip=1, workers=1)
    two = fused_door_rooms(budget, "val", 3, skip=0, workers=2)
    for a, b in zip(one, two[1:], strict=True):
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    walk_idms, cells, seg_h, _ = two[0]
    assert walk_idms.ndim == 3 and 1 <= walk_idms.shape[0] <= 4 and walk_idms.shape[1:] == cells.shape
    assert seg_h.shape == (cells.shape[0] + 1, cells.shape[1])


def test_the_fused_door_stage_trains_and_calibrates(tmp_path: Path) -> None:
    torch.manual_seed(0)
    torch.save(UNet(1, 2, width=4).state_dict(), tmp_path / FUSED_FILE)
    budget = TrainBudget(
        width=4, n_fused=0, n_fused_val=0, n_fused_doors=6, n_fused_doors_val=3, fused_door_epochs=1
    )
    val = train_fused_doors(tmp_path, tmp_path, budget, lambda _: None)
    assert len(val) == 3 and all(g.x.shape[1] == n_walks_node_features() for g in val)
    state = torch.load(tmp_path / DOORS_FUSED_FILE, weights_only=True)
    torch.manual_seed(7)  # the stage's initialisation seed (budget.seed + 7): it trained away from it
    fresh = DoorGCN(n_node_features=n_walks_node_features()).state_dict()
    assert any(not torch.equal(state[k], v) for k, v in fresh.items())
    history = json.loads((tmp_path / "doors_fused.history.json").read_text())
    assert len(history["main"]) == 1 and history["door_weight"] > 1.0
    _, t, ece = calibrate_fused_doors(tmp_path, budget, lambda _: None)
    assert 0.0 < t < 100.0 and 0.0 <= ece["after"] <= 1.0 and ece["n"] > 0
