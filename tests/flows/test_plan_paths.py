"""The fast planning path makes the plans of the plain one.

Fast: ``w2m plan-many`` with its batches on two threads or two worker processes, the door network's
edge-conditioned convolutions run once per distinct edge feature. Plain: one room per cascade call,
on this thread, the door network's convolutions on PyTorch Geometric's ``NNConv`` (what the shipped
network was trained with) with the same weights. Geometry must be equal; confidences may differ by
float rounding only.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
import torch
from torch import Tensor, nn
from torch_geometric.nn import NNConv  # type: ignore[import-untyped]
from typer.testing import CliRunner

from flows.cli import app
from storage.models import DEFAULT_MODEL_DIR, load_cascade
from w2m_core.cascade import CascadeModels, cascade_method
from w2m_core.errors import W2MError
from w2m_core.nn import DoorGraphBatch, EdgeConditionedConv
from w2m_core.pipeline import plan_walks
from w2m_core.planfile import write_plan_geojson
from w2m_core.recordings import write_walk_csv
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.types import Plan

N_ROOMS = 40


class _NNConv(nn.Module):
    """PyG's NNConv holding an EdgeConditionedConv's weights, called as the door network calls it."""

    def __init__(self, conv: EdgeConditionedConv) -> None:
        super().__init__()
        self.conv = NNConv(conv.in_channels, conv.out_channels, copy.deepcopy(conv.nn), aggr="mean")
        self.conv.load_state_dict(conv.state_dict())

    def forward(self, x: Tensor, edge_index: Tensor, edge_attr: Tensor, groups: object = None) -> Tensor:
        out: Tensor = self.conv(x, edge_index, edge_attr)
        return out


def _assert_same_plan_file(fast: Path, plain: Path) -> None:
    """Every value of the two GeoJSON files equal, confidences to 1e-5."""

    def same(a: Any, b: Any, where: str) -> None:
        if isinstance(a, dict):
            assert a.keys() == b.keys(), where
            for k in a:
                same(a[k], b[k], f"{where}/{k}")
        elif isinstance(a, list):
            assert len(a) == len(b), where
            for k, (x, y) in enumerate(zip(a, b, strict=True)):
                same(x, y, f"{where}[{k}]")
        elif "confidence" in where:
            assert a == pytest.approx(b, abs=1e-5), where
        else:
            assert a == b, where

    same(json.loads(fast.read_text()), json.loads(plain.read_text()), fast.name)


def _plain_models() -> CascadeModels:
    models = copy.deepcopy(load_cascade(DEFAULT_MODEL_DIR))
    models.doors.convs = nn.ModuleList(_NNConv(c) for c in models.doors.convs)
    return models


@pytest.fixture(scope="module")
def rooms(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("rooms")
    for k in range(N_ROOMS):
        write_walk_csv(
            make_sample(k, SampleSpec(family="complex", seed=99)).walks[0], root / f"room-{k:02d}.csv"
        )
    return root


@pytest.mark.parametrize("pool", ["threads", "processes"])
def test_plan_many_makes_the_plans_of_one_room_at_a_time(pool: str, rooms: Path, tmp_path: Path) -> None:
    from w2m_core.odometry import read_recording

    args = [
        "plan-many",
        str(rooms),
        "--out",
        str(tmp_path),
        "--workers",
        "2",
        "--batch",
        "16",
        "--pool",
        pool,
    ]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    plain = _plain_models()
    method = cascade_method(plain, batch_size=1)
    compared = 0
    (tmp_path / "plain").mkdir()
    for walk_file in sorted(rooms.iterdir()):
        out = tmp_path / f"{walk_file.stem}.geojson"
        try:
            ref: Plan = plan_walks([read_recording(walk_file).framed_walk], method, plain.version)
        except W2MError:
            assert not out.exists()  # a walk too short to plan is skipped by both
            continue
        write_plan_geojson(ref, tmp_path / "plain" / out.name)
        _assert_same_plan_file(out, tmp_path / "plain" / out.name)
        compared += 1
    assert compared >= N_ROOMS - 5


def test_the_plain_door_network_is_a_different_computation_of_the_same_function() -> None:
    """The reference above is not the fast path under another name: its convolutions are PyG's."""
    plain = _plain_models()
    assert all(isinstance(c.conv, NNConv) for c in plain.doors.convs)
    shipped = load_cascade(DEFAULT_MODEL_DIR)
    assert all(isinstance(c, EdgeConditionedConv) for c in shipped.doors.convs)
    torch.manual_seed(0)
    g = DoorGraphBatch(
        x=torch.rand(30, shipped.doors.n_node_features),
        edge_index=torch.randint(0, 30, (2, 90)),
        edge_attr=torch.randint(0, 3, (90, 2)).float() / 8,
        n_nodes=(30,),
    )
    with torch.inference_mode():
        torch.testing.assert_close(plain.eval().doors(g), shipped.eval().doors(g), atol=1e-4, rtol=1e-4)
