"""Calibration of the cascade's probabilities: temperature scaling and the expected calibration error.

One temperature per stage is fitted on validation logits (:func:`stage_temperature`); the items a
stage is calibrated on are those it decides in use: the cells near the walk for the footprint, the
true interior for the furniture, the nodes of predicted boundary loops for the doors
(:func:`calibration_sets`).

References
----------
Guo, Pleiss, Sun, Weinberger, "On Calibration of Modern Neural Networks", ICML 2017.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn
from torch_geometric.data import Data  # type: ignore[import-untyped]

from w2m_core.errors import InvalidInputError
from w2m_core.nn import DoorGCN, UNet
from w2m_core.training._labels import StageArrays, furniture_arrays, predicted_door_graphs
from w2m_core.training._loops import gcn_logits, unet_logits
from w2m_core.training._params import Log
from w2m_core.types import Cell


def fit_temperature(logits: Tensor, y: Tensor, max_iter: int = 100) -> float:
    """Temperature scaling (Guo et al., ICML 2017): the T > 0 minimising the NLL of softmax(logits / T).

    Shape:
        - logits: (N, 2); y: (N,) in {0, 1}.
    """
    if logits.ndim != 2 or logits.shape[0] != y.shape[0] or logits.shape[0] == 0:
        raise InvalidInputError(f"logits {tuple(logits.shape)} and y {tuple(y.shape)} do not match")
    log_t = torch.zeros(1, requires_grad=True)
    opt = torch.optim.LBFGS([log_t], lr=0.1, max_iter=max_iter)
    lg, yy = logits.detach().double(), y.long()

    def closure() -> Tensor:
        opt.zero_grad()
        loss = nn.functional.cross_entropy(lg / torch.exp(log_t.double()), yy)
        loss.backward()  # type: ignore[no-untyped-call]
        return loss

    opt.step(closure)  # type: ignore[no-untyped-call]
    return float(torch.exp(log_t).item())


def expected_calibration_error(p: NDArray[np.floating], y: NDArray[np.integer], n_bins: int = 15) -> float:
    """Expected calibration error of binary probabilities (equal-width bins on the predicted class).

    ECE = sum over bins of (bin weight) * |accuracy - mean confidence|, with the confidence of the
    predicted class, max(p, 1 - p).

    Examples
    --------
    >>> import numpy as np
    >>> round(expected_calibration_error(np.array([0.9, 0.9, 0.9, 0.9]), np.array([1, 1, 1, 0])), 3)
    0.15
    """
    pp = np.asarray(p, dtype=np.float64).ravel()
    yy = np.asarray(y).ravel().astype(bool)
    if pp.size == 0 or pp.size != yy.size:
        raise InvalidInputError(f"p has {pp.size} values and y {yy.size}; give one label per probability")
    conf = np.maximum(pp, 1 - pp)
    correct = (pp >= 0.5) == yy
    bins = np.minimum(((conf - 0.5) / 0.5 * n_bins).astype(int), n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        sel = bins == b
        if sel.any():
            ece += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    return float(ece)


def stage_temperature(name: str, logit: Tensor, yy: Tensor, log: Log) -> tuple[float, dict[str, Any]]:
    """A stage's temperature fitted on validation logits, with the ECE before and after.

    Shape:
        - logit: (N, 2); yy: (N,) in {0, 1}.

    Returns
    -------
    The temperature and ``{"before": ECE, "after": ECE at that temperature, "n": N}``.
    """
    before = expected_calibration_error(torch.softmax(logit, 1)[:, 1].numpy(), yy.numpy())
    t = fit_temperature(logit, yy)
    after = expected_calibration_error(torch.softmax(logit / t, 1)[:, 1].numpy(), yy.numpy())
    log(f"{name}: T = {t:.3f}, ECE {before:.4f} -> {after:.4f} on {yy.numel()} validation items")
    return t, {"before": before, "after": after, "n": int(yy.numel())}


def near_walk(idm: NDArray[np.floating], radius_cells: int = 6) -> NDArray[np.bool_]:
    """(N, n, n) bool: cells within ``radius_cells`` (Chebyshev) of a cell the walk came near."""
    from scipy import ndimage

    seen = np.asarray(idm, np.float32) > 0
    return np.stack([ndimage.binary_dilation(s, iterations=radius_cells) for s in seen])


def calibration_sets(
    fp: UNet, gcn: DoorGCN, furn: UNet, val: StageArrays, n_graphs: int
) -> dict[str, tuple[Tensor, Tensor]]:
    """Validation logits and labels of the single-walk stages, the items each is calibrated on.

    ``interior``: every cell within 1.5 m of the walk (cells far from it are trivially outside);
    ``furniture``: the true interior cells, the true interior and doors as input; ``doors``: the
    nodes of the loops of the first ``n_graphs`` predicted footprints.
    """
    val_x = (val["walk"] if "walk" in val else val["idm"][:, None]).astype(np.float32)
    val_in = torch.from_numpy((val["cells"] != Cell.OUT).astype(np.int64))
    near = torch.from_numpy(near_walk(val["idm"]))
    logits_in = unet_logits(fp, val_x).permute(0, 2, 3, 1)[near]
    vx3, vy3, vm3 = furniture_arrays(val)
    m3 = torch.from_numpy(vm3)
    logits_furn = unet_logits(furn, vx3).permute(0, 2, 3, 1)[m3]
    val_graphs = predicted_door_graphs(val, fp, n_graphs)
    return {
        "interior": (logits_in, val_in[near]),
        "furniture": (logits_furn, torch.from_numpy(vy3)[m3]),
        "doors": (gcn_logits(gcn, val_graphs), torch.cat([g.y for g in val_graphs])),
    }


def fused_footprint_temperature(
    fp: UNet, vx: NDArray[np.floating], vy: NDArray[np.integer], log: Log
) -> tuple[float, dict[str, Any]]:
    """Temperature and ECE of the footprint network for several walks on fused validation maps.

    Shape:
        - vx: (N, 1, n, n) fused maps; vy: (N, n, n) interior labels. The cells near the walks count.
    """
    fp.eval()
    near = torch.from_numpy(near_walk(vx[:, 0]))
    logit = unet_logits(fp, vx).permute(0, 2, 3, 1)[near]
    return stage_temperature("interior_fused", logit, torch.from_numpy(vy)[near], log)


def fused_doors_temperature(
    gcn: DoorGCN, val_graphs: Sequence[Data], log: Log
) -> tuple[float, dict[str, Any]]:
    """Temperature and ECE of the door network for several walks on its validation graphs."""
    gcn.eval()
    y = torch.cat([g.y for g in val_graphs])
    return stage_temperature("doors_fused", gcn_logits(gcn, val_graphs), y, log)
