"""The training stages of the cascade: each fits its network on arrays and returns it with its history.

Stage 1, the footprint U-Net: curriculum pre-training on ``simple`` rooms, then ``complex`` and
``measured`` rooms (odometry errors, start/stop delays). Stage 2, the door GCN on the boundary loops
of stage 1's predicted footprints. Stage 3, the furniture U-Net from the walk, the interior and the
doors (ground truth), masked loss. For rooms with several walks: the footprint network fine-tuned on
fused maps, and a door network reading every walk (rooms generated on the fly, :mod:`._fused`).
Besides, the pix2pix-like baseline (paper Sec. 7.3). Every stage seeds torch itself (the budget's
seed plus an offset of its own), so the same arrays give the same weights on the same CPU.

The stages take their arrays and the state dicts of the networks they start from; they read and
write no file. Each returns the trained network and its history: ``{"main": [per-epoch scores],
"seconds": wall time, ...}``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor

from w2m_core.nn import N_END_FEATURES, N_NODE_FEATURES, DoorGCN, UNet
from w2m_core.training._fused import fused_arrays, fused_door_graphs, fused_door_rooms
from w2m_core.training._labels import StageArrays, furniture_arrays, pix2pix_arrays, predicted_door_graphs
from w2m_core.training._loops import train_door_gcn, train_unet
from w2m_core.training._params import Checkpoint, Checkpoints, Log, TrainBudget, TrainParams, no_checkpoints
from w2m_core.types import Cell

History = dict[str, Any]
"""A stage's history: per-epoch scores (``main``, ``pretrain``), ``seconds`` and the stage's extras."""


def walk_inputs(d: StageArrays) -> np.ndarray:
    """The footprint network's input of rooms ``d``: (N, 4, n, n) walk channels when loaded, else (N, 1, n, n) maps."""
    return d["walk"] if "walk" in d else d["idm"][:, None]


def state_in_channels(state: Mapping[str, Tensor]) -> int:
    """The input channels of a convolutional network's state dict (its first 4-D weight's second axis)."""
    return int(next(v for v in state.values() if v.ndim == 4).shape[1])


def unet_from_state(state: Mapping[str, Tensor], budget: TrainBudget) -> UNet:
    """A U-Net of the budget's size with the input and output channels of ``state``, loaded from it."""
    net = UNet(
        state_in_channels(state), int(state["head.weight"].shape[0]), width=budget.width, levels=budget.levels
    )
    net.load_state_dict(state)
    return net


def fit_footprint(
    simple: StageArrays,
    main: StageArrays,
    val: StageArrays,
    budget: TrainBudget,
    log: Log,
    checkpoints: Checkpoints = no_checkpoints,
) -> tuple[UNet, History]:
    """Stage 1: curriculum pre-training on ``simple``, then ``main`` (``complex`` + ``measured``)."""
    torch.manual_seed(budget.seed)
    t0 = time.perf_counter()
    fp = UNet(walk_inputs(main).shape[1], 2, width=budget.width, levels=budget.levels)
    val_x, val_y = walk_inputs(val).astype(np.float32), (val["cells"] != Cell.OUT).astype(np.int64)
    h_pre = _fit_interior(
        fp,
        simple,
        val_x,
        val_y,
        TrainParams(epochs=budget.pretrain_epochs, lr=2e-3, seed=budget.seed),
        log,
        checkpoints("footprint-pretrain"),
    )
    h_main = _fit_interior(
        fp,
        main,
        val_x,
        val_y,
        TrainParams(epochs=budget.footprint_epochs, lr=1e-3, seed=budget.seed + 1),
        log,
        checkpoints("footprint-main"),
    )
    return fp, {"pretrain": h_pre, "main": h_main, "seconds": time.perf_counter() - t0}


def _fit_interior(
    fp: UNet,
    d: StageArrays,
    val_x: NDArray[np.float32],
    val_y: NDArray[np.int64],
    params: TrainParams,
    log: Log,
    checkpoint: Checkpoint | None = None,
) -> list[dict[str, float]]:
    """Train a footprint network on the interior labels of the rooms ``d`` (see :func:`train_unet`)."""
    y = (d["cells"] != Cell.OUT).astype(np.int64)
    return train_unet(fp, walk_inputs(d), y, val_x, val_y, params, log=log, checkpoint=checkpoint)


def _door_weight(graphs: list[Any]) -> float:
    """The loss weight of door nodes: wall nodes per door node of the training graphs."""
    y_all = torch.cat([g.y for g in graphs])
    return float((y_all == 0).sum() / max(int((y_all == 1).sum()), 1))


def fit_doors(
    main: StageArrays,
    val: StageArrays,
    footprint: Mapping[str, Tensor],
    budget: TrainBudget,
    log: Log,
    checkpoints: Checkpoints = no_checkpoints,
) -> tuple[DoorGCN, History]:
    """Stage 2: the door GCN on the boundary loops of stage 1's predicted footprints.

    ``footprint``: stage 1's state dict. Door labels are moved from the true doors to the predicted
    loop (see :func:`w2m_core.training.transfer_door_labels`); door nodes are up-weighted. Rooms
    loaded with their walk channels (``ends_m``) give the nodes the walk-end features too.
    """
    torch.manual_seed(budget.seed + 2)
    fp = unet_from_state(footprint, budget)
    fp.eval()
    t0 = time.perf_counter()
    rng = np.random.default_rng(budget.seed + 2)
    pick = np.sort(rng.permutation(len(main["cells"]))[: budget.n_door_graphs])
    graphs = predicted_door_graphs({k: v[pick] for k, v in main.items()}, fp, budget.n_door_graphs)
    val_graphs = predicted_door_graphs(val, fp, budget.n_val_graphs)
    log(f"{len(graphs)} training graphs on predicted footprints ({time.perf_counter() - t0:.0f} s)")
    door_weight = _door_weight(graphs)
    gcn = DoorGCN(n_node_features=N_NODE_FEATURES + (N_END_FEATURES if "ends_m" in main else 0))
    h = train_door_gcn(
        gcn,
        graphs,
        val_graphs,
        TrainParams(epochs=budget.door_epochs, lr=1e-3, batch_size=16, seed=budget.seed + 2),
        door_weight=door_weight,
        log=log,
        checkpoint=checkpoints("doors"),
    )
    return gcn, {"main": h, "door_weight": door_weight, "seconds": time.perf_counter() - t0}


def fit_furniture(
    main: StageArrays,
    val: StageArrays,
    budget: TrainBudget,
    log: Log,
    checkpoints: Checkpoints = no_checkpoints,
) -> tuple[UNet, History]:
    """Stage 3: furniture from the walk, the interior and the doors (ground truth), masked loss."""
    torch.manual_seed(budget.seed + 3)
    t0 = time.perf_counter()
    x3, y3, m3 = furniture_arrays(main)
    vx3, vy3, vm3 = furniture_arrays(val)
    furn = UNet(x3.shape[1], 2, width=budget.width, levels=budget.levels)
    h = train_unet(
        furn,
        x3,
        y3,
        vx3,
        vy3,
        TrainParams(epochs=budget.furniture_epochs, lr=1e-3, seed=budget.seed + 3),
        mask=m3,
        val_mask=vm3,
        swap=(x3.shape[1] - 2, x3.shape[1] - 1),
        log=log,
        checkpoint=checkpoints("furniture"),
    )
    return furn, {"main": h, "seconds": time.perf_counter() - t0}


FusedValidation = tuple[np.ndarray, np.ndarray]
"""(N, C, n, n) fused validation maps (C = 4: the walk channels) and their (N, n, n) interior labels."""


def fit_fused_footprint(
    footprint: Mapping[str, Tensor], budget: TrainBudget, log: Log
) -> tuple[UNet, History, FusedValidation]:
    """The footprint network for several walks: stage 1's network (its state dict) fine-tuned on fused maps.

    Also returns the fused validation maps and labels it chose its epoch on (for calibration).
    """
    t0 = time.perf_counter()
    x, y = fused_arrays(budget, "train", budget.n_fused)
    vx, vy = fused_arrays(budget, "val", budget.n_fused_val)
    log(f"{len(x)} fused training maps, {len(vx)} validation maps ({time.perf_counter() - t0:.0f} s)")
    fp = UNet(int(x.shape[1]), 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(footprint)
    h = train_unet(
        fp,
        x,
        y,
        vx,
        vy,
        TrainParams(epochs=budget.fused_epochs, lr=budget.fused_lr, seed=budget.seed + 5),
        log=log,
    )
    return fp, {"main": h, "seconds": time.perf_counter() - t0}, (vx, vy)


def fit_fused_doors(
    fused_footprint: Mapping[str, Tensor], budget: TrainBudget, log: Log
) -> tuple[DoorGCN, History, list[Any]]:
    """The door network for several walks, trained on rooms whose walks were registered as at inference.

    One graph per room on the loop of the fused footprint network's footprint (``fused_footprint``:
    its state dict), reading every walk (:func:`w2m_core.nn.build_walks_door_graph`); rooms after
    those the fused footprint network learnt from, door nodes up-weighted. Also returns the
    validation graphs it chose its epoch on (for calibration).
    """
    from w2m_core.nn import n_walks_node_features

    t0 = time.perf_counter()
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(fused_footprint)
    graphs, val_graphs = fused_door_training_graphs(fp, budget)
    log(
        f"{len(graphs)} training graphs, {len(val_graphs)} validation graphs ({time.perf_counter() - t0:.0f} s)"
    )
    door_weight = _door_weight(graphs)
    torch.manual_seed(budget.seed + 7)
    gcn = DoorGCN(n_node_features=n_walks_node_features())
    h = train_door_gcn(
        gcn,
        graphs,
        val_graphs,
        TrainParams(
            epochs=budget.fused_door_epochs, lr=budget.fused_door_lr, batch_size=16, seed=budget.seed + 7
        ),
        door_weight=door_weight,
        log=log,
    )
    return gcn, {"main": h, "door_weight": door_weight, "seconds": time.perf_counter() - t0}, val_graphs


def fused_door_training_graphs(fused_fp: UNet, budget: TrainBudget) -> tuple[list[Any], list[Any]]:
    """Training and validation graphs of the door network for several walks, one per room, every walk read.

    The rooms after those the fused footprint network ``fused_fp`` learnt from, in each split.
    """
    rooms = fused_door_rooms(budget, "train", budget.n_fused_doors, skip=budget.n_fused)
    val_rooms = fused_door_rooms(budget, "val", budget.n_fused_doors_val, skip=budget.n_fused_val)
    return fused_door_graphs(fused_fp, rooms, joint=True), fused_door_graphs(fused_fp, val_rooms, joint=True)


def fit_pix2pix(main: StageArrays, val: StageArrays, budget: TrainBudget, log: Log) -> tuple[UNet, History]:
    """The pix2pix-like baseline: one U-Net from the walk to five labels (paper Sec. 7.3)."""
    torch.manual_seed(budget.seed + 4)
    t0 = time.perf_counter()
    net = UNet(1, 5, width=budget.width, levels=budget.levels)
    h = train_unet(
        net,
        main["idm"][:, None],
        pix2pix_arrays(main),
        val["idm"][:, None].astype(np.float32),
        pix2pix_arrays(val),
        TrainParams(epochs=budget.pix2pix_epochs, lr=1e-3, seed=budget.seed + 4),
        log=log,
    )
    return net, {"main": h, "seconds": time.perf_counter() - t0}
