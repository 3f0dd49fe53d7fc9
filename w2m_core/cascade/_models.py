"""The cascade's trained networks (paper Sec. 6); its thresholds are in :mod:`w2m_core.cascade_params`."""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from w2m_core.nn import DoorGCN, UNet

STAGES = ("interior", "doors", "furniture")


@dataclass(eq=False)
class CascadeModels:
    """The trained networks, their calibration temperatures and a version string.

    ``footprint_fused`` and ``doors_fused`` (optional) are the footprint and door networks for rooms
    with several walks (module docstring), calibrated by ``temperatures["interior_fused"]`` and
    ``temperatures["doors_fused"]``; ``doors_fused`` reads one graph per room
    (:func:`w2m_core.nn.build_walks_door_graph`, ``n_walks_node_features()`` features per node).
    """

    footprint: UNet
    doors: DoorGCN
    furniture: UNet
    version: str
    temperatures: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 1.0))
    footprint_fused: UNet | None = None
    doors_fused: DoorGCN | None = None

    @property
    def reads_walk_channels(self) -> bool:
        """Whether a network of the set reads the walk channels (cascade v2), not the map alone."""
        fused = self.footprint_fused
        return (
            self.footprint.in_channels > 1
            or self.furniture.in_channels > 4
            or (fused is not None and fused.in_channels > 1)
        )

    def eval(self) -> CascadeModels:
        """Put every network in inference mode."""
        self.footprint.eval()
        self.doors.eval()
        self.furniture.eval()
        for net in (self.footprint_fused, self.doors_fused):
            if net is not None:
                net.eval()
        return self


def class1_probability(logits: torch.Tensor, temperature: float) -> torch.Tensor:
    """Probability of class 1 from (..., 2, ...) logits along dim 1, with a temperature."""
    return torch.softmax(logits / temperature, dim=1)[:, 1]
