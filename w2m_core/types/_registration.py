"""How the walks of one room were registered into the frame of its first walk."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types._arrays import readonly_array


@dataclass(frozen=True, slots=True, eq=False)
class RoomRegistration:
    """The registration of a room's ``w`` walks to its first one (:func:`w2m_core.fusion.fuse_walks`).

    Attributes
    ----------
    scores : (w,) float64, normalised correlation of each walk with the first one at its
        registration (1 for the first walk, and for walks that were not registered).
    margins : (w,) float64, how far each registration's score is ahead of the best different
        placement (:class:`w2m_core.fusion.Registration`); ``inf`` for the first walk and for walks
        that were not registered.
    fused : (w,) bool, the walks whose evidence the plan uses; the first is always one. A walk left
        out (its registration was ambiguous) keeps its best pose, for drawing and the record.

    Arrays are read-only copies.
    """

    scores: NDArray[np.float64]
    margins: NDArray[np.float64]
    fused: NDArray[np.bool_]

    def __post_init__(self) -> None:
        scores = np.asarray(self.scores, dtype=np.float64)
        margins = np.asarray(self.margins, dtype=np.float64)
        fused = np.asarray(self.fused, dtype=bool)
        w = scores.shape[0] if scores.ndim == 1 else -1
        if w < 1 or margins.shape != (w,) or fused.shape != (w,):
            raise InvalidInputError(
                f"scores {scores.shape}, margins {margins.shape} and fused {fused.shape} must be (w,) "
                "arrays of one w >= 1"
            )
        if not fused[0]:
            raise InvalidInputError("the first walk sets the frame and is always fused")
        object.__setattr__(self, "scores", readonly_array(scores))
        object.__setattr__(self, "margins", readonly_array(margins))
        object.__setattr__(self, "fused", readonly_array(fused))

    @classmethod
    def unregistered(cls, n_walks: int) -> RoomRegistration:
        """``n_walks`` walks taken as they are (one frame): scores 1, margins ``inf``, all fused."""
        return cls(np.ones(n_walks), np.full(n_walks, np.inf), np.ones(n_walks, bool))

    @property
    def n_walks(self) -> int:
        """Number of walks."""
        return int(self.scores.shape[0])

    @property
    def walks_not_fused(self) -> tuple[int, ...]:
        """Indices of the walks whose evidence the plan does not use."""
        return tuple(int(k) for k in np.flatnonzero(~self.fused))

    def to_properties(self) -> dict[str, Any]:
        """The plan-file properties of the registration, rounded to 4 decimals.

        ``registration_scores``, ``registration_margins`` (``None`` for ``inf``), ``walks_not_fused``.

        >>> RoomRegistration.unregistered(2).to_properties()
        {'registration_scores': [1.0, 1.0], 'registration_margins': [None, None], 'walks_not_fused': []}
        """
        return {
            "registration_scores": [round(float(v), 4) for v in self.scores],
            "registration_margins": [round(float(v), 4) if np.isfinite(v) else None for v in self.margins],
            "walks_not_fused": list(self.walks_not_fused),
        }
