"""The composition: walks in, a floor plan out, in the frame of the first walk.

A *method* (:data:`~w2m_core.types.Method`: the cascade, :func:`w2m_core.cascade.cascade_method`;
the heuristic, :func:`w2m_core.baseline.heuristic_method`; pix2pix) maps prepared rooms
(:class:`~w2m_core.types.PreparedRoom`: the room's walks registered into the grid frame of its first
walk, with their inverse-distance maps) to labelled grids and, optionally, per-cell probabilities.
The pipeline does the rest: alignment and registration before (:func:`prepare_walks`),
vectorisation and the transform back to the first walk's frame after
(:func:`w2m_core.vectorise.grid_to_plan`).

Walks come as :class:`~w2m_core.types.Walk` or as :class:`~w2m_core.types.FramedWalk` (a walk with
its :class:`~w2m_core.types.WalkFrame`: north-up, geo anchor), which narrows their registration.
One walk is aligned to its own axes (:func:`prepare_walk`); several are registered to the first one
and fused (:func:`w2m_core.fusion.fuse_walks`). A method receives, per room, ``idm`` (the fused
inverse-distance map, the pixel-wise maximum of the fused walks' maps) and ``walk_idms`` /
``walks_grid`` (each walk's map and the registered walks); with one walk, ``walk_idms`` is
``idm[None]`` and every method gives the plan it gives a single walk.
"""

from __future__ import annotations

from collections.abc import Sequence

from w2m_core.baseline import BASELINE_VERSION, heuristic_method
from w2m_core.errors import InvalidInputError
from w2m_core.fusion import END_WEIGHT, MIN_MARGIN, FusedWalks, fuse_walks
from w2m_core.grid import MAX_PLAN_SAMPLES, align_walk, bounded_walk, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import (
    FramedWalk,
    Method,
    Orient,
    Plan,
    PreparedRoom,
    RoomRegistration,
    Walk,
    framed,
    method_orient,
)
from w2m_core.vectorise import grid_to_plan

__all__ = ["plan_many", "plan_prepared", "plan_walks", "prepare_walk", "prepare_walks", "prepared_from_fused"]


def prepare_walk(
    walk: Walk, params: GridParams = GridParams(), rotation_rad: float | None = None
) -> PreparedRoom:
    """Align a walk to the grid and rasterise it (see :func:`w2m_core.grid.align_walk`)."""
    aligned, transform = align_walk(walk, params, rotation_rad)
    return PreparedRoom(aligned, transform, walk_idm(aligned, params))


def prepare_walks(
    walks: Sequence[Walk | FramedWalk],
    params: GridParams = GridParams(),
    same_frame: bool = False,
    min_margin: float = MIN_MARGIN,
    orientation_rad: float | None = None,
    end_weight: float = END_WEIGHT,
) -> PreparedRoom:
    """Prepare a room's walks: one walk as :func:`prepare_walk`, several fused in the first one's frame.

    Parameters
    ----------
    walks : the room's walks, each in its own frame, with their frames' facts (north-up, anchor) when
        known; the first sets the frame of the plan.
    params : the grid.
    same_frame : the walks already share one frame; skip their registration
        (see :func:`w2m_core.fusion.fuse_walks`).
    min_margin : walks registered with a smaller margin are not fused
        (:func:`w2m_core.fusion.fuse_walks`).
    orientation_rad : a one-walk room's orientation (the walk is turned by minus it); ``None``: the
        walk's dominant orientation. Rooms of several walks are aligned by their first walk's.
    end_weight : weight of the walks' ends in their registration (:func:`w2m_core.fusion.fuse_walks`).

    A walk of more than :data:`~w2m_core.grid.MAX_PLAN_SAMPLES` samples is planned from an evenly
    thinned copy (:func:`w2m_core.grid.decimate_walk`), so that planning time stays bounded.

    Raises
    ------
    InvalidInputError
        If no walk is given.
    WalkTooLargeError
        If a walk, or the registered walks together, do not fit the grid.
    """
    if len(walks) == 0:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    walks = [bounded_walk(w) for w in walks]
    if len(walks) == 1:
        rotation = None if orientation_rad is None else -float(orientation_rad)
        return prepare_walk(framed(walks[0]).walk, params, rotation)
    fused = fuse_walks(walks, params, same_frame=same_frame, min_margin=min_margin, end_weight=end_weight)
    return prepared_from_fused(fused)


def prepared_from_fused(fused: FusedWalks) -> PreparedRoom:
    """A room prepared from its fused walks (:func:`w2m_core.fusion.fuse_walks`)."""
    return PreparedRoom(
        fused.walks_grid[0],
        fused.transform,
        fused.idm,
        walks_grid=fused.walks_grid,
        walk_idms=fused.idms,
        registration=RoomRegistration(fused.scores, fused.margins, fused.fused),
    )


def plan_walks(
    walks: Sequence[Walk | FramedWalk],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
    same_frame: bool = False,
) -> Plan:
    """One room's floor plan from its walk(s), in the frame of the first walk.

    Several walks are registered to the first one and fused (:func:`prepare_walks`); the plan says
    how many went in (``n_walks``), how they were registered (``registration``) and holds them all in
    the grid frame (``walks_grid``).

    Raises
    ------
    InvalidInputError, WalkTooLargeError
        As :func:`prepare_walks`.
    """
    if len(walks) == 0:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    return plan_many([walks], method, model_version, params, same_frame)[0]


def plan_prepared(
    prepared: Sequence[PreparedRoom],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
) -> list[Plan]:
    """Plans of already prepared rooms (one or more walks each), the method called once on the batch.

    A plan of several walks carries their :class:`~w2m_core.types.RoomRegistration`: the correlation
    of each walk with the first at its registration, its margin, and which walks were not fused
    (too ambiguous for their evidence to be used; they still count in ``n_walks`` and are drawn from
    ``walks_grid``).
    """
    results = method(prepared, params)
    if len(results) != len(prepared):
        raise InvalidInputError(f"the method returned {len(results)} results for {len(prepared)} rooms")
    return [
        grid_to_plan(
            grid,
            p.transform,
            p.idm,
            model_version,
            conf,
            p.n_walks,
            p.walks_grid,
            registration=p.registration if p.n_walks > 1 else None,
        )
        for p, (grid, conf) in zip(prepared, results, strict=True)
    ]


def plan_many(
    rooms: Sequence[Sequence[Walk | FramedWalk]],
    method: Method = heuristic_method,
    model_version: str = BASELINE_VERSION,
    params: GridParams = GridParams(),
    same_frame: bool = False,
    orient: Orient | None = None,
) -> list[Plan]:
    """Plans of many rooms, one or more walks each, the method called once on the whole batch.

    One-walk rooms are turned by ``orient`` (by default the method's own,
    :func:`w2m_core.types.method_orient`; without one, the walk's dominant orientation), called once
    on all of them. Walks of more than :data:`~w2m_core.grid.MAX_PLAN_SAMPLES` samples are thinned
    first (:func:`w2m_core.grid.decimate_walk`).

    Raises
    ------
    InvalidInputError
        If a room has no walk (the message names it).
    WalkTooLargeError
        If a room's walk, or its registered walks together, do not fit the grid.
    """
    for k, walks in enumerate(rooms):
        if len(walks) == 0:
            raise InvalidInputError(f"room {k}: no walk given; pass at least one walk of every room")
    rooms = [[bounded_walk(w, MAX_PLAN_SAMPLES) for w in walks] for walks in rooms]
    orient = orient if orient is not None else method_orient(method)
    angles: dict[int, float] = {}
    singles = [k for k, walks in enumerate(rooms) if len(walks) == 1]
    if orient is not None and singles:
        found = orient([framed(rooms[k][0]).walk for k in singles], params)
        angles = {k: float(a) for k, a in zip(singles, found, strict=True)}
    prepared = [
        prepare_walks(walks, params, same_frame, orientation_rad=angles.get(k))
        for k, walks in enumerate(rooms)
    ]
    return plan_prepared(prepared, method, model_version, params)
