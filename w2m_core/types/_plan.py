"""A vectorised floor plan of one room."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from shapely.geometry import LineString, MultiPolygon, Polygon

from w2m_core.errors import InvalidInputError
from w2m_core.types._grid import CellConfidence, FloorPlanGrid
from w2m_core.types._registration import RoomRegistration
from w2m_core.types._transform import RigidTransform
from w2m_core.types._walk import Walk


@dataclass(frozen=True, slots=True, eq=False)
class Plan:
    """A floor plan of one room, in the frame of its (first) walk.

    Attributes
    ----------
    footprint : the interior space enclosed by the walls, metres, walk frame.
    doors : one straight segment per door, on the footprint boundary.
    furniture : furniture regions inside the footprint.
    footprint_confidence, door_confidences, furniture_confidences : in [0, 1]; one per door and
        one per polygon of ``furniture`` (in ``furniture.geoms`` order).
    grid : the labelled grid the plan was vectorised from (grid frame).
    transform : walk frame to grid frame of ``grid``.
    confidence : per-cell probabilities on ``grid``, when the method provides them.
    model_version : which method and weights produced the plan.
    n_walks : how many walks went in.
    walks_grid : the input walks in the grid frame (for drawing and diagnostics).
    registration : how the walks were registered to the first, for a plan of several walks
        (``None`` for one walk).
    extra : other JSON-serialisable properties carried into the plan file.
    """

    footprint: Polygon
    doors: tuple[LineString, ...]
    furniture: MultiPolygon
    footprint_confidence: float
    door_confidences: tuple[float, ...]
    furniture_confidences: tuple[float, ...]
    grid: FloorPlanGrid
    transform: RigidTransform
    model_version: str
    n_walks: int = 1
    confidence: CellConfidence | None = None
    walks_grid: tuple[Walk, ...] = ()
    registration: RoomRegistration | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.door_confidences) != len(self.doors):
            raise InvalidInputError(
                f"{len(self.doors)} doors but {len(self.door_confidences)} door confidences"
            )
        if len(self.furniture_confidences) != len(self.furniture.geoms):
            raise InvalidInputError(
                f"{len(self.furniture.geoms)} furniture polygons but "
                f"{len(self.furniture_confidences)} furniture confidences"
            )
        confs = (self.footprint_confidence, *self.door_confidences, *self.furniture_confidences)
        if any(not 0.0 <= c <= 1.0 for c in confs):
            raise InvalidInputError("confidences must lie in [0, 1]")
        if self.n_walks < 1:
            raise InvalidInputError(f"n_walks={self.n_walks}; a plan needs at least one walk")
        if self.registration is not None and self.registration.n_walks != self.n_walks:
            raise InvalidInputError(
                f"the registration is of {self.registration.n_walks} walks but the plan of {self.n_walks}"
            )

    @property
    def cell_size_m(self) -> float:
        """Cell size of the plan's grid, metres."""
        return self.grid.cell_size_m
