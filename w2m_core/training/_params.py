"""Parameters of training: one fitting run (:class:`TrainParams`) and a whole training run (:class:`TrainBudget`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from w2m_core.errors import InvalidInputError

Log = Callable[[str], None]
"""Where a training step reports progress, one line at a time."""


class Checkpoint(Protocol):
    """Where a training run keeps its state after every epoch, so that an interrupted run resumes.

    The state is a dict of tensors, numbers and the random generators' states; the core never
    touches files (``storage.models.FileCheckpoint`` keeps it on disk).
    """

    def load(self) -> dict[str, Any] | None:
        """The state saved last, or ``None`` when the run starts afresh."""

    def save(self, state: dict[str, Any]) -> None:
        """Keep ``state`` (it replaces the one before)."""


Checkpoints = Callable[[str], "Checkpoint | None"]
"""A run's checkpoint per fitting run name (``"footprint-main"``, ...); ``None``: not checkpointed."""


def no_checkpoints(name: str) -> Checkpoint | None:
    """No fitting run is checkpointed."""
    return None


@dataclass(frozen=True, slots=True)
class TrainParams:
    """One training run.

    Attributes
    ----------
    epochs : passes over the training arrays.
    lr : Adam learning rate.
    batch_size : samples (rooms) per step.
    seed : seeds torch and the augmentation generator.
    augment : random quarter turns and mirror images of every batch.
    max_steps_per_epoch : cap on steps per epoch (None: the whole array).
    """

    epochs: int = 3
    lr: float = 1e-3
    batch_size: int = 32
    seed: int = 0
    augment: bool = True
    max_steps_per_epoch: int | None = None

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise InvalidInputError(f"bad training parameters {self}")


@dataclass(frozen=True)
class TrainBudget:
    """Sizes of a training run of the cascade (the defaults are what ``make train`` ships).

    Attributes
    ----------
    width, levels : first-layer width and depth of the U-Nets.
    pretrain_epochs, footprint_epochs, furniture_epochs, door_epochs, pix2pix_epochs : epochs per stage.
    n_simple, n_complex, n_measured : training rooms read from each data set.
    n_door_graphs, n_val_graphs : door graphs (rooms) for training and validation of the door network.
    n_val : validation rooms of the ``complex`` data set.
    n_fused, n_fused_val, fused_epochs, fused_lr : the footprint network for several walks.
    n_fused_doors, n_fused_doors_val, fused_door_epochs, fused_door_lr : the door network for several
        walks.
    walk_channels : the networks read the walk's ends, dwell and passes besides its inverse-distance
        map, and the door graph the walk's ends (cascade v2; ``False``: the paper's inputs).
    seed : base seed; each stage adds its own offset.
    """

    width: int = 16
    levels: int = 3
    pretrain_epochs: int = 1
    footprint_epochs: int = 4
    furniture_epochs: int = 4
    door_epochs: int = 4
    pix2pix_epochs: int = 2
    n_simple: int = 3200
    n_complex: int = 9600
    n_measured: int = 6400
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
    walk_channels: bool = True
    seed: int = 0
