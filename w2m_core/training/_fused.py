"""Training rooms with several walks, registered as at inference, generated on the fly.

The footprint network for rooms with several walks learns on fused maps and the door network for
such rooms on graphs that read every walk; both from rooms of the ``complex`` family (seed 0, the
rooms of ``data/complex``) with four walks each, 2-4 of them moved into frames of their own and
registered back (:func:`w2m_core.synth.fused.fused_training_sample`). Every room has a random stream
of its own, deterministic in the budget's seed and the room index, so the rooms do not depend on the
number of worker processes.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import torch

from w2m_core.grid import extract_boundary_loop
from w2m_core.nn import UNet, build_door_graph, door_graph_to_pyg
from w2m_core.training._labels import transfer_door_labels
from w2m_core.training._loops import unet_logits
from w2m_core.training._params import TrainBudget
from w2m_core.types import Cell

T = TypeVar("T")

FusedRoom = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""A room with several registered walks: its (w, n, n) walk maps, cells, seg_h and seg_v."""


def _fused_job(job: tuple[int, int], channels: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A room's fused input and its interior labels.

    ``channels``: the (4, n, n) fused walk channels (cascade v2) of the rooms and first walks of
    ``data/v2/complex`` (``--vary-ends``: walk ends on the door line, further in, or mid-room, as
    cascade v2's single-walk networks learnt on); else the (1, n, n) fused map (the paper's input) of
    walks with the planners' ends.
    """
    from w2m_core.nn import room_walk_maps
    from w2m_core.synth.dataset import SampleSpec
    from w2m_core.synth.fused import fused_training_sample
    from w2m_core.synth.walks import WalkEndParams

    index, seed = job
    spec = SampleSpec(family="complex", seed=0, ends=WalkEndParams() if channels else None)
    fs = fused_training_sample(index, spec, np.random.default_rng([seed, 9, index]))
    maps = room_walk_maps(fs.idm, fs.walks_grid, spec.grid) if channels else fs.idm[None]
    return maps, (fs.sample.grid.cells != Cell.OUT).astype(np.int64)


def _room_indices(split: str, n: int, skip: int = 0) -> list[int]:
    """Indices of rooms ``skip`` to ``skip + n`` of a split (of the family's room numbering)."""
    from w2m_core.synth.dataset import split_of

    return [k for k in range(20 * (n + skip) + 20) if split_of(k) == split][skip : skip + n]


def _map_rooms(job: Callable[[tuple[int, int]], T], indices: list[int], seed: int, workers: int) -> list[T]:
    """``job((index, seed))`` for every room, in order; on ``workers`` processes when more than one."""
    from concurrent.futures import ProcessPoolExecutor

    jobs = [(k, seed) for k in indices]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            return list(pool.map(job, jobs, chunksize=8))
    return [job(j) for j in jobs]


def fused_arrays(budget: TrainBudget, split: str, n: int, workers: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(N, C, n, n) fused maps and (N, n, n) interior labels of the first ``n`` rooms of a split.

    Rooms of the ``complex`` family (seed 0, the rooms of ``data/complex``) with four walks each, 2-4
    of them registered and fused as at inference; deterministic in ``budget.seed`` and the room index.
    With ``budget.walk_channels`` (cascade v2), the fused walk channels (C = 4,
    :func:`w2m_core.nn.room_walk_maps`) of walks whose ends vary as in ``data/v2``; else the fused
    inverse-distance map (C = 1).
    """
    job = functools.partial(_fused_job, channels=budget.walk_channels)
    res = _map_rooms(job, _room_indices(split, n), budget.seed, workers)
    return np.stack([r[0] for r in res]), np.stack([r[1] for r in res])


def _fused_door_job(job: tuple[int, int]) -> FusedRoom:
    from w2m_core.synth.dataset import SampleSpec
    from w2m_core.synth.fused import fused_training_sample

    index, seed = job
    fs = fused_training_sample(
        index, SampleSpec(family="complex", seed=0), np.random.default_rng([seed, 10, index])
    )
    g = fs.sample.grid
    return fs.walk_idms, g.cells, g.seg_h, g.seg_v


def fused_door_rooms(
    budget: TrainBudget, split: str, n: int, skip: int = 0, workers: int = 2
) -> list[FusedRoom]:
    """Rooms ``skip`` to ``skip + n`` of a split of the ``complex`` family (seed 0), 2-4 walks each.

    The walks are registered as at inference (:func:`w2m_core.synth.fused.fused_training_sample`, a
    random stream of its own, deterministic in ``budget.seed`` and the room index).
    """
    return _map_rooms(_fused_door_job, _room_indices(split, n, skip), budget.seed, workers)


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


def fused_data_card(budget: TrainBudget) -> dict[str, Any]:
    """The model card's entry on the training data of the footprint network for several walks."""
    return {
        "family": "complex",
        "seed": 0,
        "rooms": {"train": budget.n_fused, "val": budget.n_fused_val},
        "walks_per_room": "2-4 of 4, registered (north-up with an 8.3 degree heading error, or any heading)",
        "generator": "w2m_core.synth.fused.fused_training_sample",
        "walk_ends": "varied (w2m_core.synth.walks.WalkEndParams())" if budget.walk_channels else "planners'",
        "inputs": "walk channels, fused (4)" if budget.walk_channels else "fused inverse-distance map (1)",
        "init": "footprint.pt",
        "epochs": budget.fused_epochs,
        "lr": budget.fused_lr,
    }


def fused_doors_data_card(budget: TrainBudget) -> dict[str, Any]:
    """The model card's entry on the training data of the door network for several walks."""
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
