"""What a plan picture shows, gathered and checked in the plan's grid frame before anything is drawn.

:class:`PlanScene` holds the network input, the plan's grid, the walks (each its own polyline, with
whether the plan fused it), the plan's doors and furniture with their confidences, and the direction
of true north; :func:`scene_from_plan` builds one from a :class:`~w2m_core.types.Plan`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray
from shapely import affinity
from shapely.geometry import LineString, Polygon

from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference
from w2m_core.grid import inverse_distance_map
from w2m_core.params import GridParams
from w2m_core.render._grid_ax import check_walk_xy
from w2m_core.types import CellConfidence, FloorPlanGrid, Plan, RigidTransform, Walk

__all__ = ["PlanScene", "fused_idm", "north_in_grid_rad", "scene_from_plan"]


@dataclass(frozen=True, slots=True, eq=False)
class PlanScene:
    """Everything a plan picture shows, in the plan's grid frame (metres, origin lower-left, y up).

    Attributes
    ----------
    idm : (n, n) float64 in [0, 1], the inverse-distance map that fed the networks: the fused walks'.
    plan_grid : the plan, n x n cells.
    truth_grid : the ground truth on the same grid, or ``None``.
    walks : one entry per walk of the plan, in input order: (k, 2) grid-frame metres, or ``None``
        for a walk that is not at hand (erased). Each is drawn as its own polyline.
    fused : (w,) bool, whether the plan used each walk's evidence (the first always).
    scores, margins : (w,) the walks' registration scores and margins (for the labels), or ``None``.
    confidence : per-cell probabilities on the plan's grid, or ``None``.
    doors, door_confidences : the plan's doors (grid-frame segments) and their confidences in
        [0, 1]; ``None`` when not known (a bare grid).
    furniture, furniture_confidences : the plan's furniture polygons (grid frame) and theirs.
    north_rad : direction of true north in the grid frame, radians counter-clockwise from +x, for a
        georeferenced plan; ``None`` otherwise (no north arrow).
    title : figure title.
    scores_text : a line or a few (e.g. precision / recall / F1), printed under the title.
    """

    idm: NDArray[np.float64]
    plan_grid: FloorPlanGrid
    truth_grid: FloorPlanGrid | None = None
    walks: tuple[NDArray[np.float64] | None, ...] = ()
    fused: tuple[bool, ...] = ()
    scores: tuple[float, ...] | None = None
    margins: tuple[float, ...] | None = None
    confidence: CellConfidence | None = None
    doors: tuple[LineString, ...] | None = None
    door_confidences: tuple[float, ...] = ()
    furniture: tuple[Polygon, ...] | None = None
    furniture_confidences: tuple[float, ...] = ()
    north_rad: float | None = None
    title: str = ""
    scores_text: str | None = None

    def __post_init__(self) -> None:
        n = self.plan_grid.n_cells
        a = np.asarray(self.idm, dtype=np.float64)
        if a.shape != (n, n):
            raise InvalidInputError(f"idm has shape {a.shape}, expected ({n}, {n}) like plan_grid")
        if not np.all(np.isfinite(a)):
            raise InvalidInputError("idm contains NaN or inf")
        object.__setattr__(self, "idm", a)
        t = self.truth_grid
        if t is not None and (t.n_cells != n or not np.isclose(t.cell_size_m, self.plan_grid.cell_size_m)):
            raise InvalidInputError(
                f"truth_grid is {t.n_cells} x {t.n_cells} cells of {t.cell_size_m} m, "
                f"plan_grid {n} x {n} of {self.plan_grid.cell_size_m} m; they must match"
            )
        if self.confidence is not None and self.confidence.interior_prob.shape != (n, n):
            raise InvalidInputError(
                f"confidence.interior_prob has shape {self.confidence.interior_prob.shape}, "
                f"expected ({n}, {n})"
            )
        walks = tuple(check_walk_xy(w, f"walks[{k}]") for k, w in enumerate(self.walks))
        object.__setattr__(self, "walks", walks)
        w = len(walks)
        for name in ("fused", "scores", "margins"):
            v = getattr(self, name)
            if (v is not None or name == "fused") and len(v) != w:
                raise InvalidInputError(f"{name} has {len(v)} entries for {w} walks; give one per walk")
        if w and not self.fused[0]:
            raise InvalidInputError("the first walk sets the plan's frame and is always fused")
        for name, geoms, confs in (
            ("doors", self.doors, self.door_confidences),
            ("furniture", self.furniture, self.furniture_confidences),
        ):
            if len(confs) != (0 if geoms is None else len(geoms)):
                raise InvalidInputError(f"{len(confs)} {name} confidences for {len(geoms or ())} {name}")
            if any(not 0.0 <= c <= 1.0 for c in confs):
                raise InvalidInputError(f"{name} confidences must lie in [0, 1]")
        if self.north_rad is not None and not math.isfinite(self.north_rad):
            raise InvalidInputError(f"north_rad={self.north_rad} must be finite")

    @property
    def n_fused(self) -> int:
        """How many walks the plan fused."""
        return int(sum(self.fused))

    def walks_drawn(self, fused: bool) -> list[tuple[int, NDArray[np.float64]]]:
        """(index, samples) of the walks at hand that were (``fused=True``) or were not fused."""
        return [
            (k, xy)
            for k, (xy, f) in enumerate(zip(self.walks, self.fused, strict=True))
            if xy is not None and f == fused
        ]


def north_in_grid_rad(georef: Georeference, transform: RigidTransform) -> float:
    """Direction of true north in a plan's grid frame, radians counter-clockwise from +x.

    Parameters
    ----------
    georef : where the plan's frame lies on the earth; its ``heading_deg`` is the bearing of the
        frame's +y axis, clockwise from north, so north is +y turned counter-clockwise by it.
    transform : the plan's frame to its grid frame (``Plan.transform``).

    Examples
    --------
    >>> g = Georeference(8.54, 47.37, heading_deg=90.0)  # the frame's +y points east
    >>> round(math.degrees(north_in_grid_rad(g, RigidTransform())), 6)  # north is the frame's -x
    180.0
    """
    return math.pi / 2 + math.radians(georef.heading_deg) + transform.rotation_rad


def fused_idm(
    walks: Sequence[NDArray[np.float64] | None],
    fused: Sequence[bool],
    n_cells: int,
    cell_size_m: float,
    idm_cutoff_m: float = GridParams().idm_cutoff_m,
) -> NDArray[np.float64]:
    """The input the networks saw: the pixel-wise maximum of the fused walks' inverse-distance maps.

    Walks not fused, and walks not at hand (``None``), add nothing; no walk gives zeros.
    """
    out = np.zeros((n_cells, n_cells), np.float64)
    for xy, f in zip(walks, fused, strict=True):
        if f and xy is not None:
            out = np.maximum(out, inverse_distance_map(xy, n_cells, cell_size_m, idm_cutoff_m))
    return out


def _to_grid(geom: Any, transform: RigidTransform) -> Any:
    return affinity.affine_transform(geom, transform.shapely_coefficients())


def scene_from_plan(
    plan: Plan,
    walks_grid: Sequence[Walk | NDArray[np.float64] | None] | None = None,
    *,
    truth_grid: FloorPlanGrid | None = None,
    georef: Georeference | None = None,
    title: str = "",
    scores_text: str | None = None,
    idm_cutoff_m: float = GridParams().idm_cutoff_m,
) -> PlanScene:
    """The picture of a plan: its grid, its walks as fused or not, its features and their confidences.

    Parameters
    ----------
    plan : the plan (its walks' registration says which walks were fused).
    walks_grid : one entry per walk of the plan, in input order, on the plan's grid (metres), or
        ``None`` for a walk not at hand; default ``plan.walks_grid``. With none (a stored plan's
        ``walks_grid`` is empty) the walks are counted but not drawn.
    truth_grid : the ground truth on the plan's grid, optional.
    georef : where the plan's frame (the frame ``plan.transform`` starts from) lies on the earth;
        given, the picture has a north arrow.
    title, scores_text : as :class:`PlanScene`.
    idm_cutoff_m : cutoff of the inverse-distance map drawn as the input (the grid's).

    Raises
    ------
    InvalidInputError
        ``walks_grid`` does not hold one entry per walk of the plan, or a walk is not (k, 2) finite.
    """
    given = plan.walks_grid if walks_grid is None else tuple(walks_grid)
    if given and len(given) != plan.n_walks:
        raise InvalidInputError(
            f"walks_grid has {len(given)} walks but the plan {plan.n_walks}; give one entry per walk "
            "(None for a walk not at hand)"
        )
    walks = tuple(check_walk_xy(w, f"walks_grid[{k}]") for k, w in enumerate(given)) or (None,) * plan.n_walks
    reg = plan.registration
    fused = tuple(bool(f) for f in reg.fused) if reg is not None else (True,) * plan.n_walks
    g = plan.grid
    return PlanScene(
        idm=fused_idm(walks, fused, g.n_cells, g.cell_size_m, idm_cutoff_m),
        plan_grid=g,
        truth_grid=truth_grid,
        walks=walks,
        fused=fused,
        scores=None if reg is None else tuple(float(s) for s in reg.scores),
        margins=None if reg is None else tuple(float(m) for m in reg.margins),
        confidence=plan.confidence,
        doors=tuple(cast("LineString", _to_grid(d, plan.transform)) for d in plan.doors),
        door_confidences=tuple(plan.door_confidences),
        furniture=tuple(cast("Polygon", _to_grid(p, plan.transform)) for p in plan.furniture.geoms),
        furniture_confidences=tuple(plan.furniture_confidences),
        north_rad=None if georef is None else north_in_grid_rad(georef, plan.transform),
        title=title,
        scores_text=scores_text,
    )
