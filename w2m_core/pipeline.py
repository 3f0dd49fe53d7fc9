"""The composition: walks in, a floor plan out, in the frame of the first walk.

A *method* maps prepared rooms (each a :class:`PreparedWalk`: the room's walks registered into the
grid frame of its first walk, with their inverse-distance maps) to labelled
:class:`~w2m_core.types.FloorPlanGrid` and, optionally, per-cell probabilities. The pipeline does the
rest: alignment and registration before, vectorisation and the transform back to the first walk's
frame after.

Several walks of one room
-------------------------
A room may have any number of walks. One walk is aligned to its own axes (:func:`prepare_walk`);
several are registered to the first one and fused by :func:`w2m_core.fusion.fuse_walks`. A method
receives, per room:

- ``idm``: the fused inverse-distance map, the pixel-wise maximum of the walks' maps (the map of
  their union); a method written for one walk (pix2pix) reads only this;
- ``walk_idms``: the per-walk maps, stacked along a first axis of length ``n_walks``, and
  ``walks_grid``: the registered walks. The cascade's door stage reads them walk by walk
  (:mod:`w2m_core.cascade`); the heuristic plans each walk and merges the plans
  (:func:`merge_heuristic_grids`).

With one walk, ``walk_idms`` is ``idm[None]`` and ``walks_grid`` is ``(walk_grid,)``, and every method
gives exactly the plan it gave before several walks were supported.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon

from w2m_core.baseline import heuristic_plan_grid
from w2m_core.errors import InvalidInputError
from w2m_core.fusion import MIN_MARGIN, FusedWalks, fuse_walks
from w2m_core.geo import GeoAnchor
from w2m_core.grid import (
    FOUR_CONNECTED,
    align_walk,
    door_segments,
    footprint_polygon,
    largest_component,
    make_grid,
    mask_to_polygons,
    polygons_to_mask,
    walk_idm,
    wall_masks,
)
from w2m_core.params import GridParams
from w2m_core.types import (
    Cell,
    CellConfidence,
    FloorPlanGrid,
    Plan,
    RigidTransform,
    Seg,
    Walk,
    readonly_array,
)

BASELINE_VERSION = "heuristic-1"


@dataclass(frozen=True, slots=True, eq=False)
class PreparedWalk:
    """One room's walk(s), ready for a method: in the grid frame of the first walk.

    Attributes
    ----------
    walk_grid : the first walk in the grid frame.
    transform : the first walk's frame to the grid frame (the plan goes back through it).
    idm : (n, n) float32, the inverse-distance map I^walk; with several walks, the fused map (their
        pixel-wise maximum, the map of their union).
    walks_grid : every walk of the room in the grid frame, the first one being ``walk_grid``; left
        empty, ``(walk_grid,)``.
    walk_idms : (w, n, n) float32, the inverse-distance map of each walk of ``walks_grid``; left
        ``None``, ``idm[None]`` (one walk).
    registration_scores : (w,) float64, normalised correlation of each walk with the first one at
        its registration (:func:`w2m_core.fusion.register_to`; 1 for the first walk); left ``None``,
        all ones.
    registration_margins : (w,) float64, each walk's registration margin
        (:class:`w2m_core.fusion.Registration`; ``inf`` for the first walk); left ``None``, all ``inf``.
    fused : (w,) bool, the walks whose evidence is in ``idm`` (:attr:`w2m_core.fusion.FusedWalks.fused`;
        the first is always one); left ``None``, all. Methods read :attr:`evidence_walks` and
        :attr:`evidence_idms`; the other walks are kept for drawing and for the record.

    Arrays are read-only copies.
    """

    walk_grid: Walk
    transform: RigidTransform
    idm: NDArray[np.float32]
    walks_grid: tuple[Walk, ...] = ()
    walk_idms: NDArray[np.float32] | None = None
    registration_scores: NDArray[np.float64] | None = None
    registration_margins: NDArray[np.float64] | None = None
    fused: NDArray[np.bool_] | None = None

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
        scores = (
            np.ones(w) if self.registration_scores is None else np.asarray(self.registration_scores, float)
        )
        if scores.shape != (w,):
            raise InvalidInputError(f"registration_scores has shape {scores.shape}, expected ({w},)")
        margins = (
            np.full(w, np.inf)
            if self.registration_margins is None
            else np.asarray(self.registration_margins, float)
        )
        fused = np.ones(w, bool) if self.fused is None else np.asarray(self.fused, bool)
        if margins.shape != (w,) or fused.shape != (w,) or not fused[0]:
            raise InvalidInputError(
                f"registration_margins has shape {margins.shape} and fused {fused.shape}, expected ({w},) "
                "each, with the first walk fused"
            )
        object.__setattr__(self, "registration_margins", readonly_array(margins))
        object.__setattr__(self, "fused", readonly_array(fused))
        object.__setattr__(self, "idm", readonly_array(idm))
        object.__setattr__(self, "walks_grid", tuple(walks))
        object.__setattr__(self, "walk_idms", readonly_array(per_walk))
        object.__setattr__(self, "registration_scores", readonly_array(scores))

    @property
    def n_walks(self) -> int:
        """Number of walks of the room."""
        return len(self.walks_grid)

    @property
    def idms(self) -> NDArray[np.float32]:
        """(w, n, n) float32, the per-walk maps (``walk_idms``, never ``None`` once built)."""
        return cast("NDArray[np.float32]", self.walk_idms)

    @property
    def fused_mask(self) -> NDArray[np.bool_]:
        """(w,) bool, ``fused`` (never ``None`` once built)."""
        return cast("NDArray[np.bool_]", self.fused)

    @property
    def evidence_walks(self) -> tuple[Walk, ...]:
        """The walks whose evidence the plan uses (``walks_grid`` where ``fused``), first walk first."""
        return tuple(w for w, f in zip(self.walks_grid, self.fused_mask, strict=True) if f)

    @property
    def evidence_idms(self) -> NDArray[np.float32]:
        """(v, n, n) float32, the maps of :attr:`evidence_walks`; ``idm`` is their maximum."""
        out: NDArray[np.float32] = self.idms[self.fused_mask]
        return out


MethodResult = tuple[FloorPlanGrid, CellConfidence | None]
Method = Callable[[Sequence[PreparedWalk], GridParams], list[MethodResult]]
"""A planning method: prepared rooms in, one labelled grid (and optional probabilities) per room out,
in the same order. Called once on a whole batch; rooms may have different numbers of walks."""


def prepare_walk(
    walk: Walk, params: GridParams = GridParams(), rotation_rad: float | None = None
) -> PreparedWalk:
    """Align a walk to the grid and rasterise it (see :func:`w2m_core.grid.align_walk`)."""
    aligned, transform = align_walk(walk, params, rotation_rad)
    return PreparedWalk(aligned, transform, walk_idm(aligned, params))


def prepare_walks(
    walks: Sequence[Walk],
    params: GridParams = GridParams(),
    same_frame: bool = False,
    min_margin: float = MIN_MARGIN,
    north_up: Sequence[bool] | None = None,
    anchors: Sequence[GeoAnchor | None] | None = None,
) -> PreparedWalk:
    """Prepare a room's walks: one walk as :func:`prepare_walk`, several fused in the first one's frame.

    Parameters
    ----------
    walks : the room's walks, each in its own frame; the first sets the frame of the plan.
    params : the grid.
    same_frame : the walks already share one frame; skip their registration
        (see :func:`w2m_core.fusion.fuse_walks`).
    min_margin : walks registered with a smaller margin are not fused
        (:func:`w2m_core.fusion.fuse_walks`).
    north_up : per walk, whether its frame is north-up (:func:`w2m_core.fusion.fuse_walks`).
    anchors : per walk, its georeference or ``None`` (:func:`w2m_core.fusion.fuse_walks`).

    Raises
    ------
    InvalidInputError
        If no walk is given.
    WalkTooLargeError
        If a walk, or the registered walks together, do not fit the grid.
    """
    if len(walks) == 0:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    if len(walks) == 1:
        return prepare_walk(walks[0], params)
    return prepared_from_fused(
        fuse_walks(
            walks, params, same_frame=same_frame, min_margin=min_margin, north_up=north_up, anchors=anchors
        )
    )


def prepared_from_fused(fused: FusedWalks) -> PreparedWalk:
    """A room prepared from its fused walks (:func:`w2m_core.fusion.fuse_walks`)."""
    return PreparedWalk(
        fused.walks_grid[0],
        fused.transform,
        fused.idm,
        walks_grid=fused.walks_grid,
        walk_idms=fused.idms,
        registration_scores=fused.scores,
        registration_margins=fused.margins,
        fused=fused.fused,
    )


def heuristic_method(prepared: Sequence[PreparedWalk], params: GridParams) -> list[MethodResult]:
    """The non-learned baseline as a method (no probabilities).

    A room with several walks is planned walk by walk and the plans merged
    (:func:`merge_heuristic_grids`).
    """
    out: list[MethodResult] = []
    for p in prepared:
        grids = [heuristic_plan_grid(w.xy_m, params) for w in p.evidence_walks]
        out.append((grids[0] if len(grids) == 1 else merge_heuristic_grids(grids), None))
    return out


def merge_heuristic_grids(grids: Sequence[FloorPlanGrid], snap_m: float = 1.0) -> FloorPlanGrid:
    """Merge the heuristic's plans of several walks of one room (all on one grid).

    - footprint: the union of the footprints (largest 4-connected component, holes filled);
    - furniture: cells of the footprint that every plan covering them calls furniture (a walk that
      came through a cell shows it free);
    - doors: the door segments of every plan, each moved outward along its wall's normal onto the
      merged footprint's boundary (at most ``snap_m``; further, it is dropped; the heuristic puts
      doors where a walk touches the wall, and the union's wall there may come from another walk);
      a segment is a door where at least half of the plans (rounded up) put one, so a wall that a
      single walk of four happened to touch does not become a door.

    Merging a plan with itself gives the plan back.

    Parameters
    ----------
    grids : one plan per walk, same grid size and cell size.
    snap_m : how far a door may move out onto the merged boundary, metres.

    Raises
    ------
    InvalidInputError
        If no grid is given or their sizes differ.
    """
    if not grids:
        raise InvalidInputError("no plan given to merge")
    n, c = grids[0].n_cells, grids[0].cell_size_m
    if any(g.n_cells != n or g.cell_size_m != c for g in grids):
        raise InvalidInputError("the plans to merge lie on different grids; plan every walk on one grid")
    covered = np.sum([g.interior for g in grids], axis=0)
    interior = largest_component(covered > 0)
    if not interior.any():
        return grids[0]
    interior = ndimage.binary_fill_holes(interior, structure=FOUR_CONNECTED)
    furn_votes = np.sum([g.cells == Cell.FURN for g in grids], axis=0)
    furniture = interior & (covered > 0) & (furn_votes == covered)
    cells = np.where(furniture, Cell.FURN, np.where(interior, Cell.IN, Cell.OUT)).astype(np.uint8)
    wall_h, wall_v = wall_masks(interior)
    votes_h, votes_v = np.zeros(wall_h.shape, np.int64), np.zeros(wall_v.shape, np.int64)
    steps = round(snap_m / c)
    for g in grids:
        door_h, door_v = np.zeros_like(wall_h), np.zeros_like(wall_v)
        inside = np.pad(g.interior, 1)  # cell (i, j) at [i + 1, j + 1]; outside the grid is out
        for i, j in np.argwhere(g.seg_h == Seg.DOOR):
            out = 1 if inside[i, j + 1] else -1  # the cell below h[i, j] is inside: outward is up
            _snap(door_h, wall_h, i, j, out, 0, steps)
        for i, j in np.argwhere(g.seg_v == Seg.DOOR):
            out = 1 if inside[i + 1, j] else -1  # the cell left of v[i, j] is inside: outward is right
            _snap(door_v, wall_v, i, j, 0, out, steps)
        votes_h += door_h
        votes_v += door_v
    need = (len(grids) + 1) // 2
    return make_grid(cells, votes_h >= need, votes_v >= need, c)


def _snap(
    door: NDArray[np.bool_], wall: NDArray[np.bool_], i: int, j: int, di: int, dj: int, steps: int
) -> None:
    """Mark the first wall segment from (i, j) outward by (di, dj), within ``steps``, as a door."""
    for k in range(steps + 1):
        ii, jj = i + k * di, j + k * dj
        if not (0 <= ii < wall.shape[0] and 0 <= jj < wall.shape[1]):
            return
        if wall[ii, jj]:
            door[ii, jj] = True
            return


def evidence_confidences(
    grid: FloorPlanGrid, idm: NDArray[np.float32]
) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """Feature confidences from walk evidence, for methods without probabilities.

    - footprint: the fraction of free interior cells the walk came within the cut-off of;
    - door: the mean inverse-distance value of the interior cells just inside the door;
    - furniture region: the fraction of the free cells bordering it (4-neighbourhood) that the walk
      came within the cut-off of, i.e. how well the walk encloses it.

    Returns
    -------
    footprint confidence, door confidences (in :func:`door_segments` order), furniture confidences
    (in :func:`mask_to_polygons` order of the furniture mask).
    """
    seen = idm > 0
    free = grid.free
    fp = float(seen[free].mean()) if free.any() else 0.0
    c = grid.cell_size_m
    doors = []
    for line in door_segments(grid):
        (x0, y0), (x1, y1) = line.coords
        inside = _cells_beside(grid, x0, y0, x1, y1, c)
        doors.append(float(idm[inside[:, 0], inside[:, 1]].mean()) if inside.size else 0.0)
    furn_confs = []
    furn = mask_to_polygons(grid.furniture, c)
    for poly in furn.geoms:
        m = polygons_to_mask(poly, grid.n_cells, c)
        ring = ndimage.binary_dilation(m, FOUR_CONNECTED) & ~m & free
        furn_confs.append(float(seen[ring].mean()) if ring.any() else 0.0)
    return fp, tuple(doors), tuple(furn_confs)


def _cells_beside(
    grid: FloorPlanGrid, x0: float, y0: float, x1: float, y1: float, c: float
) -> NDArray[np.intp]:
    """Interior cells adjacent to a straight door line."""
    n = grid.n_cells
    if abs(y1 - y0) < abs(x1 - x0):
        i = round(y0 / c)
        js = np.arange(round(min(x0, x1) / c), round(max(x0, x1) / c))
        cand = np.r_[np.c_[np.full_like(js, i - 1), js], np.c_[np.full_like(js, i), js]]
    else:
        j = round(x0 / c)
        is_ = np.arange(round(min(y0, y1) / c), round(max(y0, y1) / c))
        cand = np.r_[np.c_[is_, np.full_like(is_, j - 1)], np.c_[is_, np.full_like(is_, j)]]
    ok = (cand >= 0).all(axis=1) & (cand < n).all(axis=1)
    cand = cand[ok]
    inside: NDArray[np.intp] = cand[grid.interior[cand[:, 0], cand[:, 1]]]
    return inside


def probability_confidences(
    grid: FloorPlanGrid, conf: CellConfidence
) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """Feature confidences as mean probabilities over the feature's cells or segments."""
    interior = grid.interior
    fp = float(conf.interior_prob[interior].mean()) if interior.any() else 0.0
    c = grid.cell_size_m
    doors = []
    for line in door_segments(grid):
        (x0, y0), (x1, y1) = line.coords
        if abs(y1 - y0) < abs(x1 - x0):
            i = round(y0 / c)
            j0, j1 = sorted((round(x0 / c), round(x1 / c)))
            doors.append(float(conf.door_prob_h[i, j0:j1].mean()))
        else:
            j = round(x0 / c)
            i0, i1 = sorted((round(y0 / c), round(y1 / c)))
            doors.append(float(conf.door_prob_v[i0:i1, j].mean()))
    furn = mask_to_polygons(grid.furniture, c)
    furn_confs = [float(conf.furniture_prob[polygons_to_mask(p, grid.n_cells, c)].mean()) for p in furn.geoms]
    return fp, tuple(doors), tuple(furn_confs)


def grid_to_plan(
    grid: FloorPlanGrid,
    transform: RigidTransform,
    idm: NDArray[np.float32],
    model_version: str,
    confidence: CellConfidence | None = None,
    n_walks: int = 1,
    walks_grid: tuple[Walk, ...] = (),
    extra: dict[str, Any] | None = None,
) -> Plan:
    """Vectorise a labelled grid into a :class:`~w2m_core.types.Plan` in the walk's frame.

    The footprint is the largest interior component (holes filled); furniture is clipped to it;
    doors are the straight runs of door segments.
    """
    if confidence is None:
        fp_conf, door_conf, furn_conf = evidence_confidences(grid, idm)
    else:
        fp_conf, door_conf, furn_conf = probability_confidences(grid, confidence)
    back = transform.shapely_inverse_coefficients()
    footprint = affinity.affine_transform(footprint_polygon(grid), back)
    doors = tuple(affinity.affine_transform(d, back) for d in door_segments(grid))
    furn_grid = mask_to_polygons(grid.furniture, grid.cell_size_m)
    furn_polys: list[Polygon] = []
    confs: list[float] = []
    for poly, cf in zip(furn_grid.geoms, furn_conf, strict=True):
        p = affinity.affine_transform(poly, back)
        clipped = p.intersection(footprint)
        for part in getattr(clipped, "geoms", [clipped]):
            if isinstance(part, Polygon) and part.area > 1e-9:
                furn_polys.append(shapely.set_precision(part, 1e-6))
                confs.append(cf)
    door_list: list[LineString] = list(doors)
    return Plan(
        footprint=footprint,
        doors=tuple(door_list),
        furniture=MultiPolygon(furn_polys),
        footprint_confidence=float(np.clip(fp_conf, 0, 1)),
        door_confidences=tuple(float(np.clip(x, 0, 1)) for x in door_conf),
        furniture_confidences=tuple(float(np.clip(x, 0, 1)) for x in confs),
        grid=grid,
        transform=transform,
        model_version=model_version,
        n_walks=n_walks,
        confidence=confidence,
        walks_grid=walks_grid,
        extra={} if extra is None else dict(extra),
    )


def plan_walks(
    walks: Sequence[Walk],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
    same_frame: bool = False,
    north_up: Sequence[bool] | None = None,
    anchors: Sequence[GeoAnchor | None] | None = None,
) -> Plan:
    """One room's floor plan from its walk(s), in the frame of the first walk.

    Several walks are registered to the first one and fused (:func:`prepare_walks`); the plan says
    how many went in (``n_walks``) and holds them all in the grid frame (``walks_grid``).
    ``north_up`` says, per walk, whether its frame is north-up, and ``anchors`` gives its georeference
    (or ``None``), see :func:`w2m_core.fusion.fuse_walks`.

    Raises
    ------
    InvalidInputError
        If no walk is given.
    WalkTooLargeError
        If a walk, or the registered walks together, do not fit the grid.
    """
    if len(walks) == 0:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    flags = None if north_up is None else [north_up]
    geo = None if anchors is None else [anchors]
    return plan_many([walks], method, model_version, params, same_frame, flags, geo)[0]


def plan_prepared(
    prepared: Sequence[PreparedWalk],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
) -> list[Plan]:
    """Plans of already prepared rooms (one or more walks each), the method called once on the batch.

    A room with several walks gets ``extra["registration_scores"]`` (the correlation of each walk
    with the first one at its registration), ``extra["registration_margins"]`` (how far ahead of
    the next placement that was, ``None`` for the first walk and for unambiguous ones) and
    ``extra["walks_not_fused"]`` (the indices of the walks whose registration was too ambiguous for
    their evidence to be used; they are still counted in ``n_walks`` and drawn in ``walks_grid``).
    """
    results = method(prepared, params)
    if len(results) != len(prepared):
        raise InvalidInputError(f"the method returned {len(results)} results for {len(prepared)} rooms")
    plans = []
    for p, (grid, conf) in zip(prepared, results, strict=True):
        extra = None
        if p.n_walks > 1 and p.registration_scores is not None:
            margins = p.registration_margins if p.registration_margins is not None else ()
            extra = {
                "registration_scores": [round(float(v), 4) for v in p.registration_scores],
                "registration_margins": [round(float(v), 4) if np.isfinite(v) else None for v in margins],
                "walks_not_fused": [int(k) for k in np.flatnonzero(~p.fused_mask)],
            }
        plans.append(
            grid_to_plan(grid, p.transform, p.idm, model_version, conf, p.n_walks, p.walks_grid, extra=extra)
        )
    return plans


def plan_many(
    rooms: Sequence[Sequence[Walk]],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
    same_frame: bool = False,
    north_up: Sequence[Sequence[bool]] | None = None,
    anchors: Sequence[Sequence[GeoAnchor | None]] | None = None,
) -> list[Plan]:
    """Plans of many rooms, one or more walks each, the method called once on the whole batch.

    ``north_up[k]`` flags, per walk of room ``k``, a north-up frame, and ``anchors[k]`` gives each
    walk's georeference or ``None`` (:func:`prepare_walks`).

    Raises
    ------
    InvalidInputError
        If a room has no walk (the message names it).
    WalkTooLargeError
        If a room's walk, or its registered walks together, do not fit the grid.
    """
    if north_up is not None and len(north_up) != len(rooms):
        raise InvalidInputError(
            f"{len(rooms)} rooms but north_up flags for {len(north_up)}; give one list per room"
        )
    if anchors is not None and len(anchors) != len(rooms):
        raise InvalidInputError(f"{len(rooms)} rooms but anchors for {len(anchors)}; give one list per room")
    prepared = []
    for k, walks in enumerate(rooms):
        if len(walks) == 0:
            raise InvalidInputError(f"room {k}: no walk given; pass at least one walk of every room")
        flags = None if north_up is None else north_up[k]
        geo = None if anchors is None else anchors[k]
        prepared.append(prepare_walks(walks, params, same_frame, north_up=flags, anchors=geo))
    return plan_prepared(prepared, method, model_version, params)
