"""The pix2pix-like baseline (paper Sec. 7.3): one image-to-image network, walk -> five labels.

A single U-Net maps the inverse-distance map straight to per-cell labels out / in / furniture /
wall / door, where "wall" and "door" are the interior cells along the boundary (a wall or door
segment on one of their sides). Decoding: the interior is every non-out cell (largest component,
holes filled, no graph cut); doors are the boundary segments whose inside cell is labelled door,
cleaned as in the paper (isolated nodes dropped, widths normalised to 1 m); furniture is the
furniture label inside the interior. It measures what the cascade's staging buys.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.grid import FOUR_CONNECTED, extract_boundary_loop, largest_component, make_grid
from w2m_core.nn import UNet
from w2m_core.params import GridParams
from w2m_core.postprocess import clean_door_labels, loop_labels_to_door_masks
from w2m_core.types import Cell, FloorPlanGrid, Method, MethodResult, PreparedRoom, Seg

P2P_OUT, P2P_IN, P2P_FURN, P2P_WALL, P2P_DOOR = range(5)


def pix2pix_targets(grid: FloorPlanGrid) -> NDArray[np.int64]:
    """(n, n) five-class targets of a labelled grid (door > wall > furniture > in > out)."""
    t = np.where(grid.cells == Cell.FURN, P2P_FURN, np.where(grid.interior, P2P_IN, P2P_OUT)).astype(np.int64)
    h, v = grid.seg_h, grid.seg_v
    inside = grid.interior
    for label, value in ((P2P_WALL, Seg.WALL), (P2P_DOOR, Seg.DOOR)):
        mark = (h[:-1] == value) | (h[1:] == value) | (v[:, :-1] == value) | (v[:, 1:] == value)
        t[mark & inside] = label
    return t


@torch.no_grad()
def pix2pix_decode(labels: NDArray[np.integer], cell_size_m: float = 0.25) -> FloorPlanGrid:
    """A labelled grid from (n, n) five-class predictions."""
    lab = np.asarray(labels)
    interior = largest_component(lab != P2P_OUT)
    n = lab.shape[0]
    if not interior.any():
        return make_grid(np.zeros((n, n), np.uint8), cell_size_m=cell_size_m)
    interior = ndimage.binary_fill_holes(interior, structure=FOUR_CONNECTED)
    loop = extract_boundary_loop(interior, cell_size_m)
    ci = loop.inside_cell
    is_door = lab[ci[:, 0], ci[:, 1]] == P2P_DOOR
    door_h, door_v = loop_labels_to_door_masks(clean_door_labels(is_door, loop), loop, n)
    furn = (lab == P2P_FURN) & interior
    cells = np.where(furn, Cell.FURN, np.where(interior, Cell.IN, Cell.OUT)).astype(np.uint8)
    return make_grid(cells, door_h, door_v, cell_size_m)


@torch.no_grad()
def pix2pix_predict(model: UNet, idm: NDArray[np.floating], batch_size: int = 64) -> list[FloorPlanGrid]:
    """Plan a batch of (B, n, n) inverse-distance maps with a trained five-class U-Net."""
    model.eval()
    x = np.asarray(idm, np.float32)
    out: list[FloorPlanGrid] = []
    for k in range(0, len(x), batch_size):
        pred = model(torch.from_numpy(x[k : k + batch_size, None])).argmax(dim=1).numpy()
        out.extend(pix2pix_decode(p) for p in pred)
    return out


def pix2pix_method(model: UNet, batch_size: int = 64) -> Method:
    """The baseline as a :data:`w2m_core.pipeline.Method` (no calibrated probabilities)."""

    def method(prepared: Sequence[PreparedRoom], grid: GridParams) -> list[MethodResult]:
        idm = np.stack([p.idm for p in prepared])
        return [(g, None) for g in pix2pix_predict(model, idm, batch_size)]

    return method
