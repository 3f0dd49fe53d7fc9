"""``w2m train`` / ``make train``: train the cascade's networks, calibrate them, ship them.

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

VERSION = "w2m-cascade-1.2"
"""1: footprint, doors, furniture; 1.1: and a footprint network for several walks; 1.2: and a door
network for several walks."""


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
    n_fused: int = 1600
    n_fused_val: int = 200
    fused_epochs: int = 4
    fused_lr: float = 3e-4
    n_fused_doors: int = 2400
    n_fused_doors_val: int = 300
    fused_door_epochs: int = 5
    fused_door_lr: float = 1e-3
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
FUSED_FILE = "footprint_fused.pt"
DOORS_FUSED_FILE = "doors_fused.pt"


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


def _fused_job(job: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    from w2m_core.synth.dataset import SampleSpec
    from w2m_core.synth.fused import fused_training_sample

    index, seed = job
    fs = fused_training_sample(
        index, SampleSpec(family="complex", seed=0), np.random.default_rng([seed, 9, index])
    )
    return fs.idm, (fs.sample.grid.cells != Cell.OUT).astype(np.int64)


def fused_arrays(budget: TrainBudget, split: str, n: int, workers: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(N, 1, n, n) fused maps and (N, n, n) interior labels of the first ``n`` rooms of a split.

    Rooms of the ``complex`` family (seed 0, the rooms of ``data/complex``) with four walks each, 2-4
    of them registered and fused as at inference; deterministic in ``budget.seed`` and the room index.
    """
    from concurrent.futures import ProcessPoolExecutor

    from w2m_core.synth.dataset import split_of

    indices = [k for k in range(20 * n + 20) if split_of(k) == split][:n]
    jobs = [(k, budget.seed) for k in indices]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            res = list(pool.map(_fused_job, jobs, chunksize=8))
    else:
        res = [_fused_job(j) for j in jobs]
    return np.stack([r[0] for r in res])[:, None], np.stack([r[1] for r in res])


def train_fused_footprint(
    data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]
) -> tuple[np.ndarray, np.ndarray]:
    """The footprint network for several walks: stage 1's network fine-tuned on fused maps.

    Returns the fused validation maps and labels it chose its epoch on (for :func:`calibrate_fused`).
    """
    t0 = time.perf_counter()
    x, y = fused_arrays(budget, "train", budget.n_fused)
    vx, vy = fused_arrays(budget, "val", budget.n_fused_val)
    log(f"{len(x)} fused training maps, {len(vx)} validation maps ({time.perf_counter() - t0:.0f} s)")
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(torch.load(out / STAGE_FILES["footprint"], map_location="cpu", weights_only=True))
    h = train_unet(
        fp,
        x,
        y,
        vx,
        vy,
        TrainParams(epochs=budget.fused_epochs, lr=budget.fused_lr, seed=budget.seed + 5),
        log=log,
    )
    torch.save(fp.state_dict(), out / FUSED_FILE)
    (out / "footprint_fused.history.json").write_text(
        json.dumps({"main": h, "seconds": time.perf_counter() - t0}, indent=2) + "\n"
    )
    return vx, vy


def calibrate_fused(
    out: Path,
    budget: TrainBudget,
    log: Callable[[str], None],
    val: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[UNet, float, dict[str, Any]]:
    """The fused footprint network of ``out``, its temperature and ECE on the fused validation maps.

    ``val``: those maps and labels when already made (:func:`fused_arrays`), else they are made.
    """
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(torch.load(out / FUSED_FILE, map_location="cpu", weights_only=True))
    fp.eval()
    vx, vy = val if val is not None else fused_arrays(budget, "val", budget.n_fused_val)
    near = torch.from_numpy(_near_walk(vx[:, 0]))
    logit = unet_logits(fp, vx).permute(0, 2, 3, 1)[near]
    t, ece = _temperature("interior_fused", logit, torch.from_numpy(vy)[near], log)
    return fp, t, ece


def _fused_door_job(job: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    from w2m_core.synth.dataset import SampleSpec
    from w2m_core.synth.fused import fused_training_sample

    index, seed = job
    fs = fused_training_sample(
        index, SampleSpec(family="complex", seed=0), np.random.default_rng([seed, 10, index])
    )
    g = fs.sample.grid
    return fs.walk_idms, g.cells, g.seg_h, g.seg_v


FusedRoom = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""A room with several registered walks: its (w, n, n) walk maps, cells, seg_h and seg_v."""


def fused_door_rooms(
    budget: TrainBudget, split: str, n: int, skip: int = 0, workers: int = 2
) -> list[FusedRoom]:
    """Rooms ``skip`` to ``skip + n`` of a split of the ``complex`` family (seed 0), 2-4 walks each.

    The walks are registered as at inference (:func:`w2m_core.synth.fused.fused_training_sample`, a
    random stream of its own, deterministic in ``budget.seed`` and the room index).
    """
    from concurrent.futures import ProcessPoolExecutor

    from w2m_core.synth.dataset import split_of

    indices = [k for k in range(20 * (n + skip) + 20) if split_of(k) == split][skip : skip + n]
    jobs = [(k, budget.seed) for k in indices]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            return list(pool.map(_fused_door_job, jobs, chunksize=8))
    return [_fused_door_job(j) for j in jobs]


def fused_door_graphs(fused_fp: UNet, rooms: list[FusedRoom], joint: bool) -> list[Any]:
    """Door graphs of rooms with several registered walks, on their loops as the cascade finds them.

    The boundary loop is that of the fused footprint network's regularised footprint on the fused map
    (threshold 0.5). ``joint``: one graph per room reading every walk
    (:func:`w2m_core.nn.build_walks_door_graph`); else one graph per walk, reading that walk's map.
    Labels are moved from the true doors (:func:`w2m_core.training.transfer_door_labels`).
    """
    from w2m_core.grid import door_segments
    from w2m_core.nn import build_walks_door_graph
    from w2m_core.postprocess import regularise_footprint
    from w2m_core.types import FloorPlanGrid

    fused_fp.eval()
    fused = np.stack([r[0].max(axis=0) for r in rooms])[:, None].astype(np.float32)
    p_in = torch.softmax(unet_logits(fused_fp, fused), dim=1)[:, 1].numpy()
    out = []
    for b, (walk_idms, cells, seg_h, seg_v) in enumerate(rooms):
        pred = p_in[b] >= 0.5
        loop = extract_boundary_loop(regularise_footprint(pred if pred.any() else fused[b, 0] > 0))
        y = transfer_door_labels(loop, door_segments(FloorPlanGrid(cells, seg_h, seg_v)))
        if joint:
            out.append(door_graph_to_pyg(build_walks_door_graph(loop, walk_idms), y))
        else:
            out.extend(door_graph_to_pyg(build_door_graph(loop, m), y) for m in walk_idms)
    return out


def train_fused_doors(
    data_root: Path, out: Path, budget: TrainBudget, log: Callable[[str], None]
) -> list[Any]:
    """The door network for several walks, trained on rooms whose walks were registered as at inference.

    One graph per room on the loop of the fused footprint network's footprint (that network must be
    in ``out``), reading every walk (:func:`w2m_core.nn.build_walks_door_graph`); rooms after those
    the fused footprint network learnt from, door nodes up-weighted. Returns the validation graphs
    it chose its epoch on (for :func:`calibrate_fused_doors`).
    """
    from w2m_core.nn import n_walks_node_features

    t0 = time.perf_counter()
    fp = UNet(1, 2, width=budget.width, levels=budget.levels)
    fp.load_state_dict(torch.load(out / FUSED_FILE, map_location="cpu", weights_only=True))
    rooms = fused_door_rooms(budget, "train", budget.n_fused_doors, skip=budget.n_fused)
    val_rooms = fused_door_rooms(budget, "val", budget.n_fused_doors_val, skip=budget.n_fused_val)
    graphs = fused_door_graphs(fp, rooms, joint=True)
    val_graphs = fused_door_graphs(fp, val_rooms, joint=True)
    log(
        f"{len(graphs)} training graphs, {len(val_graphs)} validation graphs ({time.perf_counter() - t0:.0f} s)"
    )
    y_all = torch.cat([g.y for g in graphs])
    door_weight = float((y_all == 0).sum() / max(int((y_all == 1).sum()), 1))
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
    torch.save(gcn.state_dict(), out / DOORS_FUSED_FILE)
    (out / "doors_fused.history.json").write_text(
        json.dumps({"main": h, "door_weight": door_weight, "seconds": time.perf_counter() - t0}, indent=2)
        + "\n"
    )
    return val_graphs


def calibrate_fused_doors(
    out: Path, budget: TrainBudget, log: Callable[[str], None], val_graphs: list[Any] | None = None
) -> tuple[DoorGCN, float, dict[str, Any]]:
    """The fused door network of ``out``, its temperature and ECE on the fused validation graphs.

    ``val_graphs``: those graphs when already made (:func:`train_fused_doors`), else they are made.
    """
    from w2m_core.nn import n_walks_node_features

    gcn = DoorGCN(n_node_features=n_walks_node_features())
    gcn.load_state_dict(torch.load(out / DOORS_FUSED_FILE, map_location="cpu", weights_only=True))
    gcn.eval()
    if val_graphs is None:
        fp = UNet(1, 2, width=budget.width, levels=budget.levels)
        fp.load_state_dict(torch.load(out / FUSED_FILE, map_location="cpu", weights_only=True))
        rooms = fused_door_rooms(budget, "val", budget.n_fused_doors_val, skip=budget.n_fused_val)
        val_graphs = fused_door_graphs(fp, rooms, joint=True)
    y = torch.cat([g.y for g in val_graphs])
    t, ece = _temperature("doors_fused", gcn_logits(gcn, val_graphs), y, log)
    return gcn, t, ece


def _temperature(
    name: str, logit: torch.Tensor, yy: torch.Tensor, log: Callable[[str], None]
) -> tuple[float, dict[str, Any]]:
    """A stage's temperature fitted on validation logits, with the ECE before and after."""
    before = expected_calibration_error(torch.softmax(logit, 1)[:, 1].numpy(), yy.numpy())
    t = fit_temperature(logit, yy)
    after = expected_calibration_error(torch.softmax(logit / t, 1)[:, 1].numpy(), yy.numpy())
    log(f"{name}: T = {t:.3f}, ECE {before:.4f} -> {after:.4f} on {yy.numel()} validation items")
    return t, {"before": before, "after": after, "n": int(yy.numel())}


def _fused_card(budget: TrainBudget) -> dict[str, Any]:
    return {
        "family": "complex",
        "seed": 0,
        "rooms": {"train": budget.n_fused, "val": budget.n_fused_val},
        "walks_per_room": "2-4 of 4, registered (north-up with an 8.3 degree heading error, or any heading)",
        "generator": "w2m_core.synth.fused.fused_training_sample",
        "init": "footprint.pt",
        "epochs": budget.fused_epochs,
        "lr": budget.fused_lr,
    }


def add_fused_footprint(out: Path, budget: TrainBudget, log: Callable[[str], None]) -> dict[str, Any]:
    """Train and calibrate the fused footprint network into an existing model folder, and amend its card.

    What ``make train`` does for this network (stage ``footprint-fused`` then ``calibrate``), for a
    folder whose other networks are already trained: they are not touched.
    """
    val = train_fused_footprint(out, out, budget, log)
    _, t, ece = calibrate_fused(out, budget, log, val)
    keys = ("n_fused", "n_fused_val", "fused_epochs", "fused_lr")
    return _amend_card(
        out, budget, FUSED_FILE, "interior_fused", (t, ece), keys, ("fused", _fused_card(budget))
    )


def add_fused_doors(out: Path, budget: TrainBudget, log: Callable[[str], None]) -> dict[str, Any]:
    """Train and calibrate the fused door network into an existing model folder, and amend its card.

    What ``make train`` does for this network (stage ``doors-fused`` then ``calibrate``), for a folder
    whose other networks (the fused footprint network included) are already trained: they are not
    touched.
    """
    from w2m_core.nn import n_walks_node_features

    val = train_fused_doors(out, out, budget, log)
    _, t, ece = calibrate_fused_doors(out, budget, log, val)
    keys = ("n_fused_doors", "n_fused_doors_val", "fused_door_epochs", "fused_door_lr")
    data = ("fused_doors", _fused_doors_card(budget))
    card = _amend_card(out, budget, DOORS_FUSED_FILE, "doors_fused", (t, ece), keys, data)
    card["architecture"]["doors_fused_node_features"] = n_walks_node_features()
    (out / "card.json").write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
    return card


def _amend_card(
    out: Path,
    budget: TrainBudget,
    file: str,
    stage: str,
    calibration: tuple[float, dict[str, Any]],
    budget_keys: tuple[str, ...],
    data: tuple[str, dict[str, Any]],
) -> dict[str, Any]:
    """Add one network (``file``, its history beside it) to the card of ``out``.

    Its temperature, ECE, sha256, history, budget and data entries; the version becomes ``VERSION``.
    """
    from storage.models import read_card, sha256_of

    name = Path(file).stem
    card = read_card(out)
    card["temperatures"][stage], card["calibration_ece_val"][stage] = calibration
    card["sha256"][file] = sha256_of(out / file)
    card["history"][name] = json.loads((out / f"{name}.history.json").read_text())
    card["budget"] = {**card["budget"], **{k: v for k, v in asdict(budget).items() if k in budget_keys}}
    card["data"][data[0]] = data[1]
    card["version"] = VERSION
    (out / "card.json").write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
    return card


def _fused_doors_card(budget: TrainBudget) -> dict[str, Any]:
    return {
        "family": "complex",
        "seed": 0,
        "rooms": {
            "train": f"{budget.n_fused_doors} (training rooms {budget.n_fused} on)",
            "val": f"{budget.n_fused_doors_val} (validation rooms {budget.n_fused_val} on)",
        },
        "walks_per_room": "2-4 of 4, registered (north-up with an 8.3 degree heading error, or any heading)",
        "generator": "w2m_core.synth.fused.fused_training_sample",
        "graphs": "one per room on the fused footprint network's loop, w2m_core.nn.build_walks_door_graph",
        "epochs": budget.fused_door_epochs,
        "lr": budget.fused_door_lr,
    }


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
        temps[name], ece[name] = _temperature(name, logit, yy, log)
    if fused_calibration is not None:
        temps["interior_fused"], ece["interior_fused"] = fused_calibration
    if doors_calibration is not None:
        temps["doors_fused"], ece["doors_fused"] = doors_calibration
    history = {
        name: json.loads((out / f"{name}.history.json").read_text())
        for name in (*STAGE_FILES, "footprint_fused", "doors_fused", "pix2pix")
        if (out / f"{name}.history.json").is_file()
    }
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
            **({"fused": _fused_card(budget)} if fused is not None else {}),
            **({"fused_doors": _fused_doors_card(budget)} if fused_doors is not None else {}),
        },
        "trained_on": {"machine": platform.machine(), "torch": torch.__version__},
    }
    models = CascadeModels(fp, gcn, furn, VERSION, temps, footprint_fused=fused, doors_fused=fused_doors)
    return save_cascade(models, out, card)


def _near_walk(idm: np.ndarray, radius_cells: int = 6) -> np.ndarray:
    """(N, n, n) bool: cells within ``radius_cells`` (Chebyshev) of a cell the walk came near."""
    from scipy import ndimage

    seen = np.asarray(idm, np.float32) > 0
    return np.stack([ndimage.binary_dilation(s, iterations=radius_cells) for s in seen])


STAGES: dict[str, Callable[[Path, Path, TrainBudget, Callable[[str], None]], Any]] = {
    "footprint": train_footprint,
    "footprint-fused": train_fused_footprint,
    "doors-fused": train_fused_doors,
    "doors": train_doors,
    "furniture": train_furniture,
    "pix2pix": train_pix2pix,
    "calibrate": calibrate_and_ship,
}
