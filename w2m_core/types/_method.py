"""What a planning method takes and gives: prepared rooms in, labelled grids out."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.params import GridParams
from w2m_core.types._arrays import readonly_array
from w2m_core.types._grid import CellConfidence, FloorPlanGrid
from w2m_core.types._registration import RoomRegistration
from w2m_core.types._transform import RigidTransform
from w2m_core.types._walk import Walk


@dataclass(frozen=True, slots=True, eq=False)
class PreparedRoom:
    """One room's walk(s), ready for a method: in the grid frame of the first walk.

    Attributes
    ----------
    walk_grid : the first walk in the grid frame.
    transform : the first walk's frame to the grid frame (the plan goes back through it).
    idm : (n, n) float32, the inverse-distance map I^walk (paper Sec. 3.2); with several walks, the
        fused map (their pixel-wise maximum, the map of their union).
    walks_grid : every walk of the room in the grid frame, the first one being ``walk_grid``; left
        empty, ``(walk_grid,)``.
    walk_idms : (w, n, n) float32, the inverse-distance map of each walk of ``walks_grid``; left
        ``None``, ``idm[None]`` (one walk).
    registration : how the walks were registered to the first (:func:`w2m_core.fusion.fuse_walks`);
        left ``None``, :meth:`RoomRegistration.unregistered`. Methods read :attr:`evidence_walks`
        and :attr:`evidence_idms`; the walks not fused are kept for drawing and for the record.

    Arrays are read-only copies.
    """

    walk_grid: Walk
    transform: RigidTransform
    idm: NDArray[np.float32]
    walks_grid: tuple[Walk, ...] = ()
    walk_idms: NDArray[np.float32] | None = None
    registration: RoomRegistration | None = None

    def __post_init__(self) -> None:
        idm = np.asarray(self.idm, dtype=np.float32)
        if idm.ndim != 2 or idm.shape[0] != idm.shape[1]:
            raise InvalidInputError(f"idm has shape {idm.shape}, expected a square (n, n)")
        walks = self.walks_grid or (self.walk_grid,)
        if walks[0] is not self.walk_grid:
            raise InvalidInputError("walks_grid must start with walk_grid, the walk that sets the frame")
        w = len(walks)
        per_walk = idm[None] if self.walk_idms is None else np.asarray(self.walk_idms, dtype=np.float32)
        if per_walk.shape != (w, *idm.shape):
            raise InvalidInputError(
                f"walk_idms has shape {per_walk.shape}, expected ({w}, {idm.shape[0]}, {idm.shape[1]}): "
                "one map per walk of walks_grid"
            )
        reg = RoomRegistration.unregistered(w) if self.registration is None else self.registration
        if reg.n_walks != w:
            raise InvalidInputError(f"the registration is of {reg.n_walks} walks, walks_grid holds {w}")
        object.__setattr__(self, "idm", readonly_array(idm))
        object.__setattr__(self, "walks_grid", tuple(walks))
        object.__setattr__(self, "walk_idms", readonly_array(per_walk))
        object.__setattr__(self, "registration", reg)

    @property
    def n_walks(self) -> int:
        """Number of walks of the room."""
        return len(self.walks_grid)

    @property
    def idms(self) -> NDArray[np.float32]:
        """(w, n, n) float32, the per-walk maps (``walk_idms``, never ``None`` once built)."""
        return cast("NDArray[np.float32]", self.walk_idms)

    @property
    def walk_registration(self) -> RoomRegistration:
        """``registration`` (never ``None`` once built)."""
        return cast("RoomRegistration", self.registration)

    @property
    def fused_mask(self) -> NDArray[np.bool_]:
        """(w,) bool, the walks whose evidence is used (:attr:`RoomRegistration.fused`)."""
        return self.walk_registration.fused

    @property
    def evidence_walks(self) -> tuple[Walk, ...]:
        """The walks whose evidence the plan uses (``walks_grid`` where fused), first walk first."""
        return tuple(w for w, f in zip(self.walks_grid, self.fused_mask, strict=True) if f)

    @property
    def evidence_idms(self) -> NDArray[np.float32]:
        """(v, n, n) float32, the maps of :attr:`evidence_walks`; ``idm`` is their maximum."""
        out: NDArray[np.float32] = self.idms[self.fused_mask]
        return out


MethodResult = tuple[FloorPlanGrid, CellConfidence | None]
"""A method's answer for one room: the labelled grid and, optionally, its per-cell probabilities."""

Method = Callable[[Sequence[PreparedRoom], GridParams], list[MethodResult]]
"""A planning method: prepared rooms in, one labelled grid (and optional probabilities) per room out,
in the same order. Called once on a whole batch; rooms may have different numbers of walks. A method
may carry an ``orient`` attribute (an :data:`Orient`): the pipeline then turns one-walk rooms by its
answer instead of the walk's dominant orientation (:func:`method_orient`)."""

Orient = Callable[[Sequence[Walk], GridParams], NDArray[np.float64]]
"""Room orientations of walks, each in its own frame: (k,) radians in [-pi/4, pi/4), with the meaning of
:func:`w2m_core.grid.dominant_orientation_rad` (the walk is turned by minus it)."""


def method_orient(method: Method) -> Orient | None:
    """The orientation a method chooses for its one-walk rooms (its ``orient`` attribute), or ``None``."""
    orient: Orient | None = getattr(method, "orient", None)
    return orient
