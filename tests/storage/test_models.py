import json
from pathlib import Path

import numpy as np
import pytest
import torch

from storage.models import (
    PAPER_MODEL_DIR,
    amend_card,
    load_cascade,
    read_card,
    read_histories,
    save_cascade,
    save_stage,
)
from w2m_core.cascade import CascadeModels, run_cascade
from w2m_core.errors import ModelNotFoundError
from w2m_core.nn import (
    N_END_FEATURES,
    N_NODE_FEATURES,
    N_WALK_CHANNELS,
    DoorGCN,
    UNet,
    n_walks_node_features,
)

CARD = {"architecture": {"footprint_width": 4, "furniture_width": 4, "levels": 3}}


def _models() -> CascadeModels:
    torch.manual_seed(1)
    return CascadeModels(
        UNet(1, 2, width=4),
        DoorGCN(),
        UNet(4, 2, width=4),
        "t-1",
        {"interior": 1.5, "doors": 1.0, "furniture": 0.8},
    )


def test_round_trip_gives_identical_predictions(tmp_path: Path) -> None:
    m = _models().eval()
    card = save_cascade(m, tmp_path, CARD)
    assert set(card["sha256"]) == {"footprint.pt", "doors.pt", "furniture.pt"}
    loaded = load_cascade(tmp_path)
    assert loaded.version == "t-1" and loaded.temperatures["interior"] == 1.5
    idm = np.zeros((1, 64, 64), np.float32)
    idm[0, 30:34, 20:40] = 1.0
    (a,), (b,) = run_cascade(m, idm), run_cascade(loaded, idm)
    assert np.array_equal(a[1].interior_prob, b[1].interior_prob)


def test_saving_again_keeps_the_files_of_unchanged_networks(tmp_path: Path) -> None:
    """A network saved again with the same tensors keeps its file (and sha256); a changed one is rewritten."""
    m = _models().eval()
    first = save_cascade(m, tmp_path, CARD)
    (tmp_path / "doors.pt").write_bytes((tmp_path / "doors.pt").read_bytes())  # same bytes, new mtime
    stamp = (tmp_path / "doors.pt").stat().st_mtime_ns
    again = save_cascade(load_cascade(tmp_path), tmp_path, CARD)
    assert again["sha256"] == first["sha256"] and (tmp_path / "doors.pt").stat().st_mtime_ns == stamp
    with torch.no_grad():
        m.furniture.head.weight.add_(1.0)
    changed = save_cascade(m, tmp_path, CARD)
    assert changed["sha256"]["furniture.pt"] != first["sha256"]["furniture.pt"]
    assert changed["sha256"]["doors.pt"] == first["sha256"]["doors.pt"]
    assert torch.equal(load_cascade(tmp_path).furniture.head.weight, m.furniture.head.weight)


def test_tampered_weights_are_refused(tmp_path: Path) -> None:
    save_cascade(_models(), tmp_path, CARD)
    with (tmp_path / "doors.pt").open("ab") as f:
        f.write(b"x")
    with pytest.raises(ModelNotFoundError, match="does not match its model card"):
        load_cascade(tmp_path)


def test_missing_model_folder_says_what_to_do(tmp_path: Path) -> None:
    with pytest.raises(ModelNotFoundError, match="make train"):
        read_card(tmp_path)


def test_the_fused_footprint_network_round_trips_and_is_checked(tmp_path: Path) -> None:
    m = _models()
    torch.manual_seed(2)
    m.footprint_fused = UNet(1, 2, width=4)
    m.temperatures["interior_fused"] = 1.2
    card = save_cascade(m.eval(), tmp_path, CARD)
    assert "footprint_fused.pt" in card["sha256"]
    loaded = load_cascade(tmp_path)
    assert loaded.footprint_fused is not None and loaded.temperatures["interior_fused"] == 1.2
    idm = np.zeros((1, 64, 64), np.float32)
    idm[0, 30:34, 20:40] = 1.0
    twice = [np.stack([idm[0], idm[0]])]
    (a,), (b,) = run_cascade(m, idm, walk_idms=twice), run_cascade(loaded, idm, walk_idms=twice)
    assert np.array_equal(a[1].interior_prob, b[1].interior_prob)
    with (tmp_path / "footprint_fused.pt").open("ab") as f:
        f.write(b"x")
    with pytest.raises(ModelNotFoundError, match="does not match its model card"):
        load_cascade(tmp_path)


def test_the_fused_door_network_round_trips_and_is_checked(tmp_path: Path) -> None:
    m = _models()
    torch.manual_seed(3)
    m.doors_fused = DoorGCN(n_node_features=n_walks_node_features())
    m.temperatures["doors_fused"] = 0.9
    card = save_cascade(m.eval(), tmp_path, CARD)
    assert "doors_fused.pt" in card["sha256"]
    loaded = load_cascade(tmp_path)
    assert loaded.doors_fused is not None and loaded.temperatures["doors_fused"] == 0.9
    for a, b in zip(
        m.doors_fused.state_dict().values(), loaded.doors_fused.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b)
    with (tmp_path / "doors_fused.pt").open("ab") as f:
        f.write(b"x")
    with pytest.raises(ModelNotFoundError, match="does not match its model card"):
        load_cascade(tmp_path)


def test_the_paper_input_models_have_fused_footprint_and_door_networks() -> None:
    card = read_card(PAPER_MODEL_DIR)
    assert card["version"] == "w2m-cascade-1.2"
    assert "interior_fused" in card["temperatures"] and "fused" in card["data"]
    assert "doors_fused" in card["temperatures"] and "fused_doors" in card["data"]
    models = load_cascade(PAPER_MODEL_DIR)
    assert models.footprint_fused is not None and models.doors_fused is not None
    assert models.doors_fused.n_node_features == n_walks_node_features()
    assert models.footprint.in_channels == 1 and models.furniture.in_channels == 4


def test_the_shipped_v2_models_read_the_walk_channels_and_its_ends() -> None:
    card = read_card()
    assert card["version"] == "w2m-cascade-2.1"
    models = load_cascade()
    assert models.footprint_fused is not None and models.footprint_fused.in_channels == N_WALK_CHANNELS
    assert models.doors_fused is None  # several walks: the door network pooled over the walks
    assert models.footprint.in_channels == N_WALK_CHANNELS
    assert models.furniture.in_channels == N_WALK_CHANNELS + 3
    assert models.doors.n_node_features == N_NODE_FEATURES + N_END_FEATURES
    assert card["architecture"]["door_node_features"] == models.doors.n_node_features


def test_a_v2_model_set_round_trips_with_its_input_widths(tmp_path: Path) -> None:
    torch.manual_seed(2)
    m = CascadeModels(
        UNet(N_WALK_CHANNELS, 2, width=4),
        DoorGCN(n_node_features=N_NODE_FEATURES + N_END_FEATURES),
        UNet(N_WALK_CHANNELS + 3, 2, width=4),
        "t-2",
        footprint_fused=UNet(N_WALK_CHANNELS, 2, width=4),
    ).eval()
    save_cascade(m, tmp_path, CARD)
    loaded = load_cascade(tmp_path)
    assert loaded.footprint.in_channels == 4 and loaded.furniture.in_channels == 7
    assert loaded.footprint_fused is not None and loaded.footprint_fused.in_channels == N_WALK_CHANNELS
    assert read_card(tmp_path)["architecture"]["footprint_fused_in_channels"] == N_WALK_CHANNELS
    assert loaded.doors.n_node_features == N_NODE_FEATURES + N_END_FEATURES
    for a, b in zip(m.doors.state_dict().values(), loaded.doors.state_dict().values(), strict=True):
        assert torch.equal(a, b)


def test_a_stage_saved_then_amended_into_the_card_is_recorded_and_checked(tmp_path: Path) -> None:
    card = {**CARD, "budget": {"seed": 0}, "history": {}, "calibration_ece_val": {}, "data": {}}
    save_cascade(_models().eval(), tmp_path, card)
    torch.manual_seed(4)
    save_stage(tmp_path, "footprint_fused.pt", UNet(1, 2, width=4), {"main": [{"epoch": 1}], "seconds": 1.0})
    assert json.loads((tmp_path / "footprint_fused.history.json").read_text())["main"] == [{"epoch": 1}]
    ece = {"before": 0.2, "after": 0.1, "n": 9}
    amended = amend_card(
        tmp_path,
        "footprint_fused.pt",
        "interior_fused",
        (1.3, ece),
        {"n_fused": 4},
        ("fused", {"family": "complex"}),
        "t-2",
        architecture={"extra": 1},
    )
    assert amended == read_card(tmp_path)
    assert amended["version"] == "t-2" and amended["budget"] == {"seed": 0, "n_fused": 4}
    assert (
        amended["temperatures"]["interior_fused"] == 1.3
        and amended["calibration_ece_val"]["interior_fused"] == ece
    )
    assert amended["history"]["footprint_fused"]["seconds"] == 1.0
    assert amended["data"]["fused"] == {"family": "complex"} and amended["architecture"]["extra"] == 1
    assert read_histories(tmp_path, ("footprint", "footprint_fused")) == {
        "footprint_fused": amended["history"]["footprint_fused"]
    }
    loaded = load_cascade(tmp_path)  # the new file's sha256 is in the card
    assert loaded.footprint_fused is not None and loaded.temperatures["interior_fused"] == 1.3
