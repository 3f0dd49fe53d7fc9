"""Training loops of the cascade's networks: U-Nets on per-cell labels, the door GCN on boundary graphs.

Adam with beta1 = 0.5, beta2 = 0.999 and "keep the epoch with the best validation score", as in the
paper's Sec. 6; random quarter turns and flips as augmentation.

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 6.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn
from torch_geometric.data import Batch, Data  # type: ignore[import-untyped]

from w2m_core.nn import DoorGCN, UNet, door_loss, make_optimiser, masked_cross_entropy
from w2m_core.training._params import Checkpoint, Log, TrainParams


def augment_maps(
    x: Tensor, y: Tensor, mask: Tensor | None, k: int, flip: bool, swap: tuple[int, int] | None
) -> tuple[Tensor, Tensor, Tensor | None]:
    """Rotate (k quarter turns) and optionally mirror a batch of maps and their targets.

    Shape:
        - x: (B, C, H, W); y, mask: (B, H, W).

    ``swap`` names two channels of ``x`` that exchange meaning under a quarter turn (horizontal and
    vertical door maps); they are swapped for odd ``k``.
    """
    x = torch.rot90(x, k, dims=(2, 3))
    y = torch.rot90(y, k, dims=(1, 2))
    mask = torch.rot90(mask, k, dims=(1, 2)) if mask is not None else None
    if swap is not None and k % 2 == 1:
        idx = list(range(x.shape[1]))
        idx[swap[0]], idx[swap[1]] = idx[swap[1]], idx[swap[0]]
        x = x[:, idx]
    if flip:
        x, y = torch.flip(x, dims=(3,)), torch.flip(y, dims=(2,))
        mask = torch.flip(mask, dims=(2,)) if mask is not None else None
    return x, y, mask


def _binary_f1(pred: NDArray[np.bool_], truth: NDArray[np.bool_]) -> float:
    tp = float(np.sum(pred & truth))
    p = tp / max(float(pred.sum()), 1.0)
    r = tp / max(float(truth.sum()), 1.0)
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


@torch.no_grad()
def unet_logits(model: UNet, x: NDArray[np.floating], batch_size: int = 64) -> Tensor:
    """Logits of a U-Net over an array of inputs, in batches. Shape: (N, C, H, W) -> (N, 2, H, W)."""
    model.eval()
    outs = [
        model(torch.from_numpy(np.asarray(x[k : k + batch_size], np.float32)))
        for k in range(0, len(x), batch_size)
    ]
    return torch.cat(outs)


def train_unet(
    model: UNet,
    x: NDArray[np.floating],
    y: NDArray[np.integer],
    val_x: NDArray[np.floating],
    val_y: NDArray[np.integer],
    params: TrainParams,
    mask: NDArray[np.bool_] | None = None,
    val_mask: NDArray[np.bool_] | None = None,
    swap: tuple[int, int] | None = None,
    log: Log | None = None,
    checkpoint: Checkpoint | None = None,
) -> list[dict[str, float]]:
    """Train a U-Net for per-cell labels; the model ends with its best validation epoch.

    Parameters
    ----------
    x : (N, C, H, W) inputs.   y : (N, H, W) integer class targets (0 = background).
    val_x, val_y : validation arrays, same layout.
    mask, val_mask : (N, H, W) cells that count in the loss and the score (None: all).
    swap : input channels that swap under quarter turns (see :func:`augment_maps`).
    checkpoint : where the run keeps its state after every epoch and resumes from (None: not kept).

    Returns
    -------
    Per-epoch history: train loss, validation F1 of class 1 (on the masked cells); with more than two
    classes, the mean F1 over classes 1 .. C-1 (class 0 is the background).
    """
    torch.manual_seed(params.seed)
    rng = np.random.default_rng(params.seed)
    opt = make_optimiser(model, params.lr)

    def step(idx: NDArray[np.intp]) -> Tensor:
        idx = np.sort(idx)
        xb = torch.from_numpy(np.asarray(x[idx], np.float32))
        yb = torch.from_numpy(np.asarray(y[idx], np.int64))
        mb = torch.from_numpy(np.asarray(mask[idx], bool)) if mask is not None else None
        if params.augment:
            xb, yb, mb = augment_maps(xb, yb, mb, int(rng.integers(4)), bool(rng.integers(2)), swap)
        return masked_cross_entropy(model(xb), yb, mb)

    truth_c = np.asarray(val_y)
    m = np.asarray(val_mask, bool) if val_mask is not None else np.ones(truth_c.shape, bool)
    classes = range(1, max(int(truth_c.max()) + 1, 2))  # binary: class 1; several: macro over 1..C-1

    def score() -> float:
        pred_c = unet_logits(model, val_x).argmax(dim=1).numpy()
        return float(np.mean([_binary_f1((pred_c == c) & m, (truth_c == c) & m) for c in classes]))

    return _fit(model, opt, rng, len(x), params, step, score, "val F1", log, checkpoint)


def _fit(
    model: nn.Module,
    opt: torch.optim.Optimizer,
    rng: np.random.Generator,
    n: int,
    params: TrainParams,
    step: Callable[[NDArray[np.intp]], Tensor],
    score: Callable[[], float],
    score_name: str,
    log: Log | None,
    checkpoint: Checkpoint | None = None,
) -> list[dict[str, float]]:
    """The shared epoch loop: shuffled batches, a validation score per epoch, the best epoch kept.

    With a ``checkpoint``, the whole state (weights, optimiser, random generators, best epoch,
    history) is saved after every epoch, and a run that finds a saved state goes on from it: the
    same weights as an uninterrupted run.
    """
    best, best_state, history = -1.0, None, []
    start = 0
    saved = checkpoint.load() if checkpoint is not None else None
    if saved is not None:
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimiser"])
        rng.bit_generator.state = saved["rng"]
        torch.set_rng_state(saved["torch_rng"])
        best, best_state, history, start = (
            saved["best"],
            saved["best_state"],
            saved["history"],
            saved["epoch"],
        )
        if log:
            log(f"resumed after epoch {start}")
    for epoch in range(start, params.epochs):
        model.train()
        order = rng.permutation(n)
        steps = math.ceil(n / params.batch_size)
        if params.max_steps_per_epoch is not None:
            steps = min(steps, params.max_steps_per_epoch)
        losses = []
        for s in range(steps):
            opt.zero_grad()
            loss = step(order[s * params.batch_size : (s + 1) * params.batch_size])
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            losses.append(loss.item())
        f1 = score()
        history.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_f1": f1})
        if log:
            log(f"epoch {epoch + 1}/{params.epochs}: loss {np.mean(losses):.4f}, {score_name} {f1:.4f}")
        if f1 > best:
            best = f1
            best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
        if checkpoint is not None:
            checkpoint.save(
                {
                    "model": model.state_dict(),
                    "optimiser": opt.state_dict(),
                    "rng": rng.bit_generator.state,
                    "torch_rng": torch.get_rng_state(),
                    "best": best,
                    "best_state": best_state,
                    "history": history,
                    "epoch": epoch + 1,
                }
            )
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    return history


@torch.no_grad()
def gcn_logits(model: DoorGCN, graphs: Sequence[Data], batch_size: int = 64) -> Tensor:
    """Node logits over many graphs, concatenated in order. Shape: (sum of nodes, 2)."""
    model.eval()
    return torch.cat(
        [
            model(Batch.from_data_list(list(graphs[k : k + batch_size])))
            for k in range(0, len(graphs), batch_size)
        ]
    )


def train_door_gcn(
    model: DoorGCN,
    graphs: Sequence[Data],
    val_graphs: Sequence[Data],
    params: TrainParams,
    door_weight: float,
    log: Log | None = None,
    checkpoint: Checkpoint | None = None,
) -> list[dict[str, float]]:
    """Train the door network on labelled boundary graphs; keeps the best validation epoch.

    ``door_weight`` multiplies the loss of door nodes (they are about 5 % of all nodes).
    """
    torch.manual_seed(params.seed)
    rng = np.random.default_rng(params.seed)
    opt = make_optimiser(model, params.lr)
    val_y = torch.cat([g.y for g in val_graphs]).numpy().astype(bool)

    def step(idx: NDArray[np.intp]) -> Tensor:
        batch = Batch.from_data_list([graphs[i] for i in idx])
        return door_loss(model(batch), batch.y, door_weight)

    def score() -> float:
        return _binary_f1(gcn_logits(model, val_graphs).argmax(dim=1).numpy().astype(bool), val_y)

    return _fit(model, opt, rng, len(graphs), params, step, score, "val node F1", log, checkpoint)
