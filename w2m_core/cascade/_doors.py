"""The door stage of the cascade: door graphs on the footprint's boundary loop, classified and pooled.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021, Sec. 4.2 and 6.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from w2m_core.cascade._models import CascadeModels, class1_probability
from w2m_core.cascade_params import DoorPooling
from w2m_core.errors import InvalidInputError
from w2m_core.grid import BoundaryLoop
from w2m_core.nn import N_NODE_FEATURES, batch_door_graphs, build_door_graph, build_walks_door_graph


def pool_door_probabilities(p_walk: NDArray[np.float32], pooling: DoorPooling) -> NDArray[np.float32]:
    """Pool the per-walk door probabilities of one room's boundary segments.

    Parameters
    ----------
    p_walk : (w, m) calibrated door probability of each of the ``m`` loop segments, per walk.
    pooling : ``"max"``, ``"mean"`` or ``"noisy_or"`` (``1 - prod_k (1 - p_k)``); ``"fused"`` has a
        single row to pool.

    Returns
    -------
    (m,) float32; with one walk, its row unchanged.

    Examples
    --------
    >>> p = np.array([[0.2, 0.9], [0.6, 0.5]], np.float32)
    >>> pool_door_probabilities(p, "max"), pool_door_probabilities(p, "noisy_or").round(2)
    (array([0.6, 0.9], dtype=float32), array([0.68, 0.95], dtype=float32))
    """
    p = np.asarray(p_walk, dtype=np.float32)
    if p.ndim != 2 or p.shape[0] < 1:
        raise InvalidInputError(f"p_walk has shape {p.shape}, expected (w, m) with w >= 1")
    out: NDArray[np.float32]
    if p.shape[0] == 1:
        out = p[0]
    elif pooling == "mean":
        out = p.mean(axis=0)
    elif pooling == "noisy_or":
        out = (1.0 - np.prod(1.0 - p, axis=0)).astype(np.float32)
    elif pooling == "fused":
        raise InvalidInputError("door_pooling='fused' classifies one graph per room; nothing to pool")
    else:
        out = np.asarray(p.max(axis=0), dtype=np.float32)
    return out


def door_probabilities(
    models: CascadeModels,
    loops: Sequence[BoundaryLoop],
    door_maps: Sequence[NDArray[np.float32]],
    several: NDArray[np.bool_],
    endpoints_m: NDArray[np.floating] | Sequence[NDArray[np.floating]] | None = None,
) -> list[NDArray[np.float32]]:
    """Per room, the calibrated door probabilities of its loop segments: (rows, m), a row to pool each.

    Rooms of one walk, and rooms of several when the model set has no ``doors_fused``, go through
    ``models.doors`` with one graph per walk (a row per walk). Rooms of several walks go through
    ``models.doors_fused`` with one graph per room reading every walk
    (:func:`w2m_core.nn.build_walks_door_graph`; one row). A door network with walk-end features
    (cascade v2) reads each walk's own two ends from ``endpoints_m`` (rows ``2k, 2k + 1`` of walk k).
    """
    with_ends = models.doors.n_node_features > N_NODE_FEATURES
    if with_ends and endpoints_m is None:
        raise InvalidInputError(
            f"the door network of {models.version} reads the walk's ends; pass endpoints_m"
        )

    def ends_of(b: int, k: int, w: int) -> NDArray[np.float64] | None:
        if not with_ends or endpoints_m is None:
            return None
        e = np.asarray(endpoints_m[b], np.float64).reshape(-1, 2)
        return e if w == 1 or len(e) != 2 * w else e[2 * k : 2 * k + 2]

    fused_net = models.doors_fused
    joint = several if fused_net is not None else np.zeros(len(loops), bool)
    out: list[NDArray[np.float32]] = [np.zeros((0, len(lp)), np.float32) for lp in loops]
    for members, net, stage in ((~joint, models.doors, "doors"), (joint, fused_net, "doors_fused")):
        rooms = [int(b) for b in np.flatnonzero(members)]
        if not rooms or net is None:
            continue
        if stage == "doors":
            graphs = [
                build_door_graph(loops[b], m, ends_m=ends_of(b, k, len(door_maps[b])))
                for b in rooms
                for k, m in enumerate(door_maps[b])
            ]
            rows = [len(door_maps[b]) for b in rooms]
        else:
            graphs = [build_walks_door_graph(loops[b], door_maps[b]) for b in rooms]
            rows = [1] * len(rooms)
        logits = net(batch_door_graphs(graphs))
        p = class1_probability(logits, models.temperatures.get(stage, 1.0)).numpy()
        sizes = [r * len(loops[b]) for r, b in zip(rows, rooms, strict=True)]
        for b, r, chunk in zip(rooms, rows, np.split(p, np.cumsum(sizes)[:-1]), strict=True):
            out[b] = chunk.reshape(r, len(loops[b]))
    return out


def door_stage_maps(
    x: NDArray[np.float32], walk_idms: Sequence[NDArray[np.floating]] | None, pooling: DoorPooling
) -> list[NDArray[np.float32]]:
    """Per room, the (w, n, n) maps the door graphs read: the walks' own, or the fused one."""
    if walk_idms is None:
        return [x[b][None] for b in range(x.shape[0])]
    if len(walk_idms) != x.shape[0]:
        raise InvalidInputError(f"walk_idms has {len(walk_idms)} rooms but idm has {x.shape[0]}")
    maps = []
    for b, w in enumerate(walk_idms):
        m = np.asarray(w, dtype=np.float32)
        if m.ndim != 3 or m.shape[0] < 1 or m.shape[1:] != x.shape[1:]:
            raise InvalidInputError(
                f"walk_idms[{b}] has shape {m.shape}, expected (w, {x.shape[1]}, {x.shape[2]}) with w >= 1"
            )
        maps.append(x[b][None] if pooling == "fused" else m)
    return maps
