"""``w2m train`` / ``make train``: train the cascade's networks, calibrate them, ship them.

A thin driver: each stage loads its data sets and starting weights (``storage``), fits its network
(:mod:`w2m_core.training`) and saves it with its history (``storage``); the stage ``calibrate`` fits
one temperature per stage and writes the model card.

Data: ``data/simple`` (curriculum pre-training of the footprint network), ``data/complex`` and
``data/measured`` (odometry errors, start/stop delays) for the main training of every stage;
validation on the ``complex`` validation split (temperatures and "best epoch" choice). The footprint
network for rooms with several walks (stage ``footprint-fused``) is the footprint network fine-tuned
on fused maps generated on the fly (:func:`w2m_core.synth.fused.fused_training_sample`, rooms of the
``complex`` family's training split, registered as at inference); the door network for such rooms
(stage ``doors-fused``) learns on the loops of that network's footprints of further training rooms,
one graph per room reading every walk.
Everything is seeded; the same command on the same data gives the same weights on this CPU.
"""

from __future__ import annotations

import platform
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

from storage.datasets import load_arrays, read_manifest
from storage.models import (
    DOORS_FUSED_FILE,
    FUSED_FILE,
    PIX2PIX_FILE,
    amend_card,
    file_checkpoints,
    load_state,
    read_histories,
    save_cascade,
    save_stage,
)
from storage.models import FILES as STAGE_FILES
from w2m_core import training
from w2m_core.cascade import CascadeModels
from w2m_core.errors import InvalidInputError
from w2m_core.nn import DoorGCN, UNet, n_walks_node_features
from w2m_core.training import (
    FusedRoom,
    Log,
    StageArrays,
    TrainBudget,
    fused_arrays,
    fused_door_graphs,
    fused_door_rooms,
)

__all__ = [
    "DOORS_FUSED_FILE",
    "FUSED_FILE",
    "STAGES",
    "STAGE_FILES",
    "VERSION",
    "FusedRoom",
    "TrainBudget",
    "add_fused_doors",
    "add_fused_footprint",
    "calibrate_and_ship",
    "calibrate_fused",
    "calibrate_fused_doors",
    "fused_arrays",
    "fused_door_graphs",
    "fused_door_rooms",
    "train_doors",
    "train_footprint",
    "train_furniture",
    "train_fused_doors",
    "train_fused_footprint",
    "train_pix2pix",
]

VERSION = "w2m-cascade-2.1"
"""The version of the models this training writes (its history: docs/benchmarks.md, design history)."""


def _stack(*arrays: StageArrays) -> StageArrays:
    return {k: np.concatenate([a[k] for a in arrays]) for k in arrays[0]}


def _load(data_root: Path, budget: TrainBudget) -> tuple[StageArrays, StageArrays]:
    """The main training rooms (``complex`` then ``measured``) and the ``complex`` validation rooms."""
    for name in ("complex", "measured"):
        read_manifest(data_root / name)
    ch = budget.walk_channels
    main = _stack(
        load_arrays(data_root / "complex", "train", budget.n_complex, channels=ch),
        load_arrays(data_root / "measured", "train", budget.n_measured, channels=ch),
    )
    return main, load_arrays(data_root / "complex", "val", budget.n_val, channels=ch)


def _checkpoint_dir(out: Path) -> Path:
    """Where the per-epoch checkpoints of a training run into ``out`` live (``checkpoints/`` is ignored by git)."""
    return Path("checkpoints") / out.name


def _checkpoints(out: Path) -> training.Checkpoints:
    """Per-epoch checkpoints of a training run into ``out``: an interrupted stage resumes from its last epoch."""
    return file_checkpoints(_checkpoint_dir(out))


def _done(out: Path, *names: str) -> None:
    """A stage has saved its network: its checkpoints are spent (a later run starts afresh)."""
    for name in names:
        (_checkpoint_dir(out) / f"{name}.ckpt").unlink(missing_ok=True)


def _unet(budget: TrainBudget, out: Path, file: str) -> UNet:
    """A U-Net of the budget's size with the weights (and input and output channels) of ``out / file``."""
    return training.unet_from_state(load_state(out / file), budget)


def train_footprint(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> None:
    """Stage 1: curriculum pre-training on ``simple``, then ``complex`` + ``measured``."""
    read_manifest(data_root / "simple")
    simple = load_arrays(data_root / "simple", "train", budget.n_simple, channels=budget.walk_channels)
    main, val = _load(data_root, budget)
    fp, history = training.fit_footprint(simple, main, val, budget, log, _checkpoints(out))
    save_stage(out, STAGE_FILES["footprint"], fp, history)
    _done(out, "footprint-pretrain", "footprint-main")


def train_doors(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> None:
    """Stage 2: the door GCN on the boundary loops of stage 1's predicted footprints (stage 1 must have run)."""
    main, val = _load(data_root, budget)
    footprint = load_state(out / STAGE_FILES["footprint"])
    gcn, history = training.fit_doors(main, val, footprint, budget, log, _checkpoints(out))
    save_stage(out, STAGE_FILES["doors"], gcn, history)
    _done(out, "doors")


def train_furniture(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> None:
    """Stage 3: furniture from the walk, the interior and the doors (ground truth), masked loss."""
    main, val = _load(data_root, budget)
    furn, history = training.fit_furniture(main, val, budget, log, _checkpoints(out))
    save_stage(out, STAGE_FILES["furniture"], furn, history)
    _done(out, "furniture")


def train_fused_footprint(
    data_root: Path, out: Path, budget: TrainBudget, log: Log
) -> tuple[np.ndarray, np.ndarray]:
    """The footprint network for several walks: stage 1's network fine-tuned on fused maps.

    Returns the fused validation maps and labels it chose its epoch on (for :func:`calibrate_fused`).
    With ``budget.walk_channels`` (cascade v2) the network reads the fused walk channels, else the
    fused inverse-distance map (``w2m-cascade-1``); ``footprint.pt`` must read the same.
    """
    state = load_state(out / STAGE_FILES["footprint"])
    reads = training.state_in_channels(state)
    if reads != (4 if budget.walk_channels else 1):
        raise InvalidInputError(
            f"{out / STAGE_FILES['footprint']} reads {reads} input map(s), but the budget's fused maps have "
            f"{4 if budget.walk_channels else 1}; set TrainBudget.walk_channels to match the footprint network"
        )
    fp, history, val = training.fit_fused_footprint(state, budget, log)
    save_stage(out, FUSED_FILE, fp, history)
    return val


def calibrate_fused(
    out: Path,
    budget: TrainBudget,
    log: Log,
    val: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[UNet, float, dict[str, Any]]:
    """The fused footprint network of ``out``, its temperature and ECE on the fused validation maps.

    ``val``: those maps and labels when already made (:func:`fused_arrays`), else they are made.
    """
    fp = _unet(budget, out, FUSED_FILE)
    vx, vy = val if val is not None else fused_arrays(budget, "val", budget.n_fused_val)
    t, ece = training.fused_footprint_temperature(fp, vx, vy, log)
    return fp, t, ece


def train_fused_doors(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> list[Any]:
    """The door network for several walks, trained on rooms whose walks were registered as at inference.

    The fused footprint network must be in ``out``. Returns the validation graphs it chose its epoch
    on (for :func:`calibrate_fused_doors`).
    """
    fused_state = load_state(out / FUSED_FILE)
    if training.state_in_channels(fused_state) != 1:
        raise InvalidInputError(
            f"{out / FUSED_FILE} reads the walk channels (cascade v2); doors-fused trains on the loops of a "
            "paper-input fused footprint network (w2m-cascade-1): cascade v2 pools its door network over the walks"
        )
    gcn, history, val_graphs = training.fit_fused_doors(fused_state, budget, log)
    save_stage(out, DOORS_FUSED_FILE, gcn, history)
    return val_graphs


def calibrate_fused_doors(
    out: Path, budget: TrainBudget, log: Log, val_graphs: list[Any] | None = None
) -> tuple[DoorGCN, float, dict[str, Any]]:
    """The fused door network of ``out``, its temperature and ECE on the fused validation graphs.

    ``val_graphs``: those graphs when already made (:func:`train_fused_doors`), else they are made.
    """
    gcn = DoorGCN(n_node_features=n_walks_node_features())
    gcn.load_state_dict(load_state(out / DOORS_FUSED_FILE))
    gcn.eval()
    if val_graphs is None:
        fp = _unet(budget, out, FUSED_FILE)
        rooms = fused_door_rooms(budget, "val", budget.n_fused_doors_val, skip=budget.n_fused_val)
        val_graphs = fused_door_graphs(fp, rooms, joint=True)
    t, ece = training.fused_doors_temperature(gcn, val_graphs, log)
    return gcn, t, ece


def add_fused_footprint(out: Path, budget: TrainBudget, log: Log) -> dict[str, Any]:
    """Train and calibrate the fused footprint network into an existing model folder, and amend its card.

    What ``make train`` does for this network (stage ``footprint-fused`` then ``calibrate``), for a
    folder whose other networks are already trained: they are not touched.
    """
    val = train_fused_footprint(out, out, budget, log)
    fp, t, ece = calibrate_fused(out, budget, log, val)
    keys = ("n_fused", "n_fused_val", "fused_epochs", "fused_lr")
    data = ("fused", training.fused_data_card(budget))
    architecture = {"footprint_fused_in_channels": fp.in_channels}
    return _amend(out, budget, FUSED_FILE, "interior_fused", (t, ece), keys, data, architecture)


def add_fused_doors(out: Path, budget: TrainBudget, log: Log) -> dict[str, Any]:
    """Train and calibrate the fused door network into an existing model folder, and amend its card.

    What ``make train`` does for this network (stage ``doors-fused`` then ``calibrate``), for a folder
    whose other networks (the fused footprint network included) are already trained: they are not
    touched.
    """
    val = train_fused_doors(out, out, budget, log)
    _, t, ece = calibrate_fused_doors(out, budget, log, val)
    keys = ("n_fused_doors", "n_fused_doors_val", "fused_door_epochs", "fused_door_lr")
    data = ("fused_doors", training.fused_doors_data_card(budget))
    architecture = {"doors_fused_node_features": n_walks_node_features()}
    return _amend(out, budget, DOORS_FUSED_FILE, "doors_fused", (t, ece), keys, data, architecture)


def _amend(
    out: Path,
    budget: TrainBudget,
    file: str,
    stage: str,
    calibration: tuple[float, dict[str, Any]],
    budget_keys: tuple[str, ...],
    data: tuple[str, dict[str, Any]],
    architecture: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Add one network (``file``, its history beside it) to the card of ``out`` (:func:`storage.models.amend_card`).

    Its temperature, ECE, sha256, history, the budget entries ``budget_keys`` and its data entry; the
    version becomes ``VERSION``.
    """
    entries = {k: v for k, v in asdict(budget).items() if k in budget_keys}
    return amend_card(out, file, stage, calibration, entries, data, VERSION, architecture)


def train_pix2pix(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> None:
    """The pix2pix-like baseline: one U-Net from the walk to five labels (paper Sec. 7.3)."""
    main, val = _load(data_root, budget)
    net, history = training.fit_pix2pix(main, val, budget, log)
    save_stage(out, PIX2PIX_FILE, net, history)


def calibrate_and_ship(data_root: Path, out: Path, budget: TrainBudget, log: Log) -> dict[str, Any]:
    """Fit one temperature per stage on the validation split, measure ECE, write the model card."""
    _, val = _load(data_root, budget)
    fp = training.unet_from_state(load_state(out / STAGE_FILES["footprint"]), budget).eval()
    furn = training.unet_from_state(load_state(out / STAGE_FILES["furniture"]), budget).eval()
    door_state = load_state(out / STAGE_FILES["doors"])
    gcn = DoorGCN(n_node_features=int(door_state["convs.0.lin.weight"].shape[1]))
    gcn.load_state_dict(door_state)
    gcn.eval()
    fused: UNet | None = None
    fused_calibration: tuple[float, dict[str, Any]] | None = None
    if (out / FUSED_FILE).is_file():
        fused, t_fused, ece_fused = calibrate_fused(out, budget, log)
        fused_calibration = (t_fused, ece_fused)
    fused_doors: DoorGCN | None = None
    doors_calibration: tuple[float, dict[str, Any]] | None = None
    if (out / DOORS_FUSED_FILE).is_file():
        fused_doors, t_doors, ece_doors = calibrate_fused_doors(out, budget, log)
        doors_calibration = (t_doors, ece_doors)
    temps: dict[str, float] = {}
    ece: dict[str, Any] = {}
    for name, (logit, yy) in training.calibration_sets(fp, gcn, furn, val, budget.n_val_graphs).items():
        temps[name], ece[name] = training.stage_temperature(name, logit, yy, log)
    if fused_calibration is not None:
        temps["interior_fused"], ece["interior_fused"] = fused_calibration
    if doors_calibration is not None:
        temps["doors_fused"], ece["doors_fused"] = doors_calibration
    history = read_histories(out, (*STAGE_FILES, "footprint_fused", "doors_fused", "pix2pix"))
    card = {
        "architecture": {
            "footprint_width": budget.width,
            "furniture_width": budget.width,
            "levels": budget.levels,
            "door_blocks": [64, 128, 128, 64, 2],
            "door_filter_hidden": [16, 32],
            **({"doors_fused_node_features": fused_doors.n_node_features} if fused_doors is not None else {}),
        },
        "budget": asdict(budget),
        "history": history,
        "calibration_ece_val": ece,
        "data": {
            **{name: read_manifest(data_root / name)["spec"] for name in ("simple", "complex", "measured")},
            **({"fused": training.fused_data_card(budget)} if fused is not None else {}),
            **({"fused_doors": training.fused_doors_data_card(budget)} if fused_doors is not None else {}),
        },
        "trained_on": {"machine": platform.machine(), "torch": torch.__version__},
    }
    models = CascadeModels(fp, gcn, furn, VERSION, temps, footprint_fused=fused, doors_fused=fused_doors)
    return save_cascade(models, out, card)


STAGES: dict[str, Callable[[Path, Path, TrainBudget, Log], Any]] = {
    "footprint": train_footprint,
    "footprint-fused": train_fused_footprint,
    "doors-fused": train_fused_doors,
    "doors": train_doors,
    "furniture": train_furniture,
    "pix2pix": train_pix2pix,
    "calibrate": calibrate_and_ship,
}
