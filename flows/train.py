"""``w2m train`` / ``make train``: train the cascade's three networks, calibrate them, ship them.

Data: ``data/simple`` (curriculum pre-training of the footprint network), ``data/complex`` and
``data/measured`` (odometry errors, start/stop delays) for the main training of every stage;
validation on the ``complex`` validation split (temperatures and "best epoch" choice).
Everything is seeded; the same command on the same data gives the same weights on this CPU.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from storage.datasets import load_arrays, read_manifest
from storage.models import save_cascade
from w2m_core.cascade import CascadeModels, furniture_input
from w2m_core.grid import extract_boundary_loop
from w2m_core.nn import DoorGCN, UNet, build_door_graph, door_graph_to_pyg
from w2m_core.training import (
    TrainParams,
    expected_calibration_error,
    fit_temperature,
    gcn_logits,
    train_door_gcn,
    train_unet,
    transfer_door_labels,
    unet_logits,
)
from w2m_core.types import Cell

VERSION = "w2m-cascade-1"


@dataclass(frozen=True)
class TrainBudget:
    """Sizes of a training run (the defaults are what ``make train`` ships)."""

    width: int = 16
    levels: int = 3
    pretrain_epochs: int = 1
    footprint_epochs: int = 2
    furniture_epochs: int = 2
    door_epochs: int = 4
    pix2pix_epochs: int = 2
    n_simple: int = 8000
    n_complex: int = 16000
    n_measured: int = 8000
    n_door_graphs: int = 3000
    n_val: int = 1000
    n_val_graphs: int = 500
    seed: int = 0


def _stack(*arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([a[k] for a in arrays]) for k in arrays[0]}


def _predicted_graphs(d: dict[str, np.ndarray], fp: UNet, limit: int) -> list[Any]:
    """Door graphs on the loops of *predicted* (regularised) footprints, labels moved from the truth."""
    from w2m_core.grid import door_segments
    from w2m_core.postprocess import regularise_footprint
    from w2m_core.types import FloorPlanGrid

    k = min(limit, len(d["cells"]))
    idm = d["idm"][:k].astype(np.float32)
    p_in = torch.softmax(unet_logits(fp, idm[:, None]), dim=1)[:, 1].numpy()
    out = []
    for b in range(k):
        pred = p_in[b] >= 0.5
        interior = regularise_footprint(pred if pred.any() else idm[b] > 0)
        loop = extract_boundary_loop(interior)
        truth = FloorPlanGrid(d["cells"][b], d["seg_h"][b], d["seg_v"][b])
        y = transfer_door_labels(loop, door_segments(truth))
        out.append(door_graph_to_pyg(build_door_graph(loop, idm[b]), y))
    return out


def _furniture_arrays(d: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.stack(
        [
            furniture_input(
                d["idm"][k].astype(np.float32),
                d["cells"][k] != Cell.OUT,
                d["seg_h"][k] == 2,
                d["seg_v"][k] == 2,
            )
            for k in range(len(d["cells"]))
        ]
    ).astype(np.float16)
    return x, (d["cells"] == Cell.FURN).astype(np.int64), d["cells"] != Cell.OUT


STAGE_FILES = {"footprint": "footprint.pt", "doors": "doors.pt", "furniture": "furniture.pt"}


def _load(data_root: Path, budget: TrainBudget) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    for name in ("complex", "measured"):
        read_manifest(data_root / name)
    main = _stack(
        load_arrays(data_root / "complex", "train", budget.n_complex),
        load_arrays(data_root / "measured", "train", budget.n_measured),
    )
    return main, load_arrays(data_root / "complex", "val", budget.n_val)


def _save_stage(out: Path, name: str, net: torch.nn.Module, info: dict[str, Any]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), out / STAGE_FILES[name])
    (out / f"{name}.history.json").write_text(json.dumps(info, indent=2) + "\n")


def train_footprint(data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]) -> None:
    """Stage 1: curriculum pre-training on ``simple``, then ``complex`` + ``measured``."""
    torch.manual_seed(budget.seed)
    read_manifest(data_root / "simple")
    simple = load_arrays(data_root / "simple", "train", budget.n_simple)
    main, val = _load(data_root, budget)
    t0 = time.perf_counter()
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    val_x, val_y = val["idm"][:, None].astype(np.float32), (val["cells"] != Cell.OUT).astype(np.int64)
    h_pre = train_unet(
        fp,
        simple["idm"][:, None],
        (simple["cells"] != Cell.OUT).astype(np.int64),
        val_x,
        val_y,
        TrainParams(epochs=budget.pretrain_epochs, lr=2e-3, seed=budget.seed),
        log=log,
    )
    h_main = train_unet(
        fp,
        main["idm"][:, None],
        (main["cells"] != Cell.OUT).astype(np.int64),
        val_x,
        val_y,
        TrainParams(epochs=budget.footprint_epochs, lr=1e-3, seed=budget.seed + 1),
        log=log,
    )
    _save_stage(
        out, "footprint", fp, {"pretrain": h_pre, "main": h_main, "seconds": time.perf_counter() - t0}
    )


def train_doors(data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]) -> None:
    """Stage 2: the door GCN on the boundary loops of stage 1's predicted footprints.

    Stage 1 must have run. Door labels are moved from the true doors to the predicted loop (see
    :func:`w2m_core.training.transfer_door_labels`); door nodes are up-weighted.
    """
    torch.manual_seed(budget.seed + 2)
    main, val = _load(data_root, budget)
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(torch.load(out / STAGE_FILES["footprint"], map_location="cpu", weights_only=True))
    fp.eval()
    t0 = time.perf_counter()
    rng = np.random.default_rng(budget.seed + 2)
    pick = np.sort(rng.permutation(len(main["cells"]))[: budget.n_door_graphs])
    graphs = _predicted_graphs({k: v[pick] for k, v in main.items()}, fp, budget.n_door_graphs)
    val_graphs = _predicted_graphs(val, fp, budget.n_val_graphs)
    log(f"{len(graphs)} training graphs on predicted footprints ({time.perf_counter() - t0:.0f} s)")
    y_all = torch.cat([g.y for g in graphs])
    door_weight = float((y_all == 0).sum() / max(int((y_all == 1).sum()), 1))
    gcn = DoorGCN()
    h = train_door_gcn(
        gcn,
        graphs,
        val_graphs,
        TrainParams(epochs=budget.door_epochs, lr=1e-3, batch_size=16, seed=budget.seed + 2),
        door_weight=door_weight,
        log=log,
    )
    _save_stage(
        out, "doors", gcn, {"main": h, "door_weight": door_weight, "seconds": time.perf_counter() - t0}
    )


def train_furniture(data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]) -> None:
    """Stage 3: furniture from the walk, the interior and the doors (ground truth), masked loss."""
    torch.manual_seed(budget.seed + 3)
    main, val = _load(data_root, budget)
    t0 = time.perf_counter()
    x3, y3, m3 = _furniture_arrays(main)
    vx3, vy3, vm3 = _furniture_arrays(val)
    furn = UNet(4, 2, width=budget.width, levels=budget.levels)
    h = train_unet(
        furn,
        x3,
        y3,
        vx3,
        vy3,
        TrainParams(epochs=budget.furniture_epochs, lr=1e-3, seed=budget.seed + 3),
        mask=m3,
        val_mask=vm3,
        swap=(2, 3),
        log=log,
    )
    _save_stage(out, "furniture", furn, {"main": h, "seconds": time.perf_counter() - t0})


def train_pix2pix(data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]) -> None:
    """The pix2pix-like baseline: one U-Net from the walk to five labels (paper Sec. 7.3)."""
    from w2m_core.baseline.pix2pix import pix2pix_targets
    from w2m_core.types import FloorPlanGrid

    torch.manual_seed(budget.seed + 4)
    main, val = _load(data_root, budget)
    t0 = time.perf_counter()

    def targets(d: dict[str, np.ndarray]) -> np.ndarray:
        return np.stack(
            [
                pix2pix_targets(FloorPlanGrid(d["cells"][k], d["seg_h"][k], d["seg_v"][k]))
                for k in range(len(d["cells"]))
            ]
        )

    net = UNet(1, 5, width=budget.width, levels=budget.levels)
    h = train_unet(
        net,
        main["idm"][:, None],
        targets(main),
        val["idm"][:, None].astype(np.float32),
        targets(val),
        TrainParams(epochs=budget.pix2pix_epochs, lr=1e-3, seed=budget.seed + 4),
        log=log,
    )
    out.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), out / "pix2pix.pt")
    (out / "pix2pix.history.json").write_text(
        json.dumps({"main": h, "seconds": time.perf_counter() - t0}, indent=2) + "\n"
    )


def calibrate_and_ship(
    data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]
) -> dict[str, Any]:
    """Fit one temperature per stage on the validation split, measure ECE, write the model card."""
    _, val = _load(data_root, budget)
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    gcn = DoorGCN()
    furn = UNet(4, 2, width=budget.width, levels=budget.levels)
    for name, net in (("footprint", fp), ("doors", gcn), ("furniture", furn)):
        net.load_state_dict(torch.load(out / STAGE_FILES[name], map_location="cpu", weights_only=True))
        net.eval()
    val_x = val["idm"][:, None].astype(np.float32)
    val_in = torch.from_numpy((val["cells"] != Cell.OUT).astype(np.int64))
    # interior: every cell within 1.5 m of the walk (cells far from it are trivially outside)
    near = torch.from_numpy(_near_walk(val["idm"]))
    logits_in = unet_logits(fp, val_x).permute(0, 2, 3, 1)[near]
    vx3, vy3, vm3 = _furniture_arrays(val)
    m3 = torch.from_numpy(vm3)
    logits_furn = unet_logits(furn, vx3).permute(0, 2, 3, 1)[m3]
    val_graphs = _predicted_graphs(val, fp, budget.n_val_graphs)
    temps: dict[str, float] = {}
    ece: dict[str, Any] = {}
    sets = {
        "interior": (logits_in, val_in[near]),
        "furniture": (logits_furn, torch.from_numpy(vy3)[m3]),
        "doors": (gcn_logits(gcn, val_graphs), torch.cat([g.y for g in val_graphs])),
    }
    for name, (logit, yy) in sets.items():
        before = expected_calibration_error(torch.softmax(logit, 1)[:, 1].numpy(), yy.numpy())
        t = fit_temperature(logit, yy)
        after = expected_calibration_error(torch.softmax(logit / t, 1)[:, 1].numpy(), yy.numpy())
        temps[name] = t
        ece[name] = {"before": before, "after": after, "n": int(yy.numel())}
        log(f"{name}: T = {t:.3f}, ECE {before:.4f} -> {after:.4f} on {yy.numel()} validation items")
    history = {
        name: json.loads((out / f"{name}.history.json").read_text())
        for name in (*STAGE_FILES, "pix2pix")
        if (out / f"{name}.history.json").is_file()
    }
    card = {
        "architecture": {
            "footprint_width": budget.width,
            "furniture_width": budget.width,
            "levels": budget.levels,
            "door_blocks": [64, 128, 128, 64, 2],
            "door_filter_hidden": [16, 32],
        },
        "budget": asdict(budget),
        "history": history,
        "calibration_ece_val": ece,
        "data": {name: read_manifest(data_root / name)["spec"] for name in ("simple", "complex", "measured")},
        "trained_on": {"machine": platform.machine(), "torch": torch.__version__},
    }
    models = CascadeModels(fp, gcn, furn, VERSION, temps)
    return save_cascade(models, out, card)


def _near_walk(idm: np.ndarray, radius_cells: int = 6) -> np.ndarray:
    """(N, n, n) bool: cells within ``radius_cells`` (Chebyshev) of a cell the walk came near."""
    from scipy import ndimage

    seen = np.asarray(idm, np.float32) > 0
    return np.stack([ndimage.binary_dilation(s, iterations=radius_cells) for s in seen])


STAGES: dict[str, Callable[[Path, Path, TrainBudget, Callable[[str], None]], Any]] = {
    "footprint": train_footprint,
    "doors": train_doors,
    "furniture": train_furniture,
    "pix2pix": train_pix2pix,
    "calibrate": calibrate_and_ship,
}
