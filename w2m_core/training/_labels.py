"""Training inputs and labels of the cascade's stages, from stored rooms as arrays.

The stage arrays are dicts as :func:`storage.datasets.load_arrays` returns them: ``idm`` (N, n, n)
walk maps, ``cells`` (N, n, n), ``seg_h`` (N, n+1, n) and ``seg_v`` (N, n, n+1) labels.
The door network learns on the boundary loops of *predicted* footprints (paper Sec. 4.2), so its
labels are moved from the true doors to those loops (:func:`transfer_door_labels`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
import torch
from numpy.typing import NDArray
from shapely.geometry import LineString

from w2m_core.cascade import furniture_input
from w2m_core.grid import BoundaryLoop, extract_boundary_loop
from w2m_core.nn import UNet, build_door_graph, door_graph_to_pyg
from w2m_core.training._loops import unet_logits
from w2m_core.types import Cell

StageArrays = dict[str, np.ndarray]
"""Stacked rooms: ``idm``, ``cells``, ``seg_h``, ``seg_v`` (and ``index``) arrays of N rooms each."""


def transfer_door_labels(
    loop: BoundaryLoop, true_doors: Sequence[LineString], max_dist_m: float = 0.5
) -> NDArray[np.int64]:
    """Door targets for a *predicted* boundary loop from the true doors.

    The door network runs on the loops of predicted footprints, whose walls can sit a cell or two
    away from the true ones; a loop segment is labelled door when it is parallel to a true door and
    its midpoint lies within ``max_dist_m`` of it.

    Returns
    -------
    (m,) int64, 1 = door, 0 = wall.
    """
    m = len(loop)
    out = np.zeros(m, dtype=np.int64)
    if not true_doors or m == 0:
        return out
    mid = (loop.start_m + loop.end_m) / 2
    pts = shapely.points(mid[:, 0], mid[:, 1])
    horizontal = loop.orientation == 0
    for door in true_doors:
        (x0, y0), (x1, y1) = door.coords[0], door.coords[-1]
        door_is_h = abs(x1 - x0) >= abs(y1 - y0)
        near = shapely.distance(pts, door) <= max_dist_m + 1e-9
        out[near & (horizontal == door_is_h)] = 1
    return out


def predicted_door_graphs(d: StageArrays, fp: UNet, limit: int) -> list[Any]:
    """Door graphs on the loops of *predicted* (regularised) footprints, labels moved from the truth.

    One graph for each of the first ``limit`` rooms of ``d``, on the boundary loop of the footprint
    network ``fp``'s regularised footprint (threshold 0.5; the walked cells when it predicts none).
    Rooms with their walk channels (``walk``, ``ends_m``) give ``fp`` all four maps and the nodes the
    walk-end features.
    """
    from w2m_core.grid import door_segments
    from w2m_core.postprocess import regularise_footprint
    from w2m_core.types import FloorPlanGrid

    k = min(limit, len(d["cells"]))
    idm = d["idm"][:k].astype(np.float32)
    x = d["walk"][:k] if "walk" in d else idm[:, None]
    p_in = torch.softmax(unet_logits(fp, x), dim=1)[:, 1].numpy()
    out = []
    for b in range(k):
        pred = p_in[b] >= 0.5
        interior = regularise_footprint(pred if pred.any() else idm[b] > 0)
        loop = extract_boundary_loop(interior)
        truth = FloorPlanGrid(d["cells"][b], d["seg_h"][b], d["seg_v"][b])
        y = transfer_door_labels(loop, door_segments(truth))
        ends = d["ends_m"][b] if "ends_m" in d else None
        out.append(door_graph_to_pyg(build_door_graph(loop, idm[b], ends_m=ends), y))
    return out


def furniture_arrays(d: StageArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The furniture stage's inputs, targets and loss mask.

    Returns
    -------
    x : (N, C + 3, n, n) float16, :func:`w2m_core.cascade.furniture_input` of the walk's maps (its
        ``C = 4`` walk channels when loaded, else its inverse-distance map), the true interior and
        the true doors.
    y : (N, n, n) int64, 1 = furniture.
    mask : (N, n, n) bool, the true interior (the cells that count in the loss).
    """
    x = np.stack(
        [
            furniture_input(
                (d["walk"] if "walk" in d else d["idm"])[k].astype(np.float32),
                d["cells"][k] != Cell.OUT,
                d["seg_h"][k] == 2,
                d["seg_v"][k] == 2,
            )
            for k in range(len(d["cells"]))
        ]
    ).astype(np.float16)
    return x, (d["cells"] == Cell.FURN).astype(np.int64), d["cells"] != Cell.OUT


def pix2pix_arrays(d: StageArrays) -> np.ndarray:
    """(N, n, n) five-class targets of the pix2pix-like baseline (:func:`w2m_core.baseline.pix2pix.pix2pix_targets`)."""
    from w2m_core.baseline.pix2pix import pix2pix_targets
    from w2m_core.types import FloorPlanGrid

    return np.stack(
        [
            pix2pix_targets(FloorPlanGrid(d["cells"][k], d["seg_h"][k], d["seg_v"][k]))
            for k in range(len(d["cells"]))
        ]
    )
