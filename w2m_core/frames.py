"""Frames of a room: where its walks and its plan lie in the room's own frame.

A room's frame is that of its first stored walk, or, for a georeferenced room, its local east/north
frame turned by its heading (:class:`w2m_core.geo.Georeference`). The core plans a room in the frame
of its first walk (:func:`w2m_core.pipeline.plan_walks`); :func:`registered_to_first` says where it
registered each walk, :func:`place_walks_in_room` where that frame and each registered walk then lie
in the room, and :func:`plan_in_frame` moves the plan there. The storage keeps the results (each
walk's ``to_room``, the plan in room metres) and does no geometry of its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon

from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference
from w2m_core.grid import walks_in_first_frame
from w2m_core.types import FramedWalk, Plan, RigidTransform, Walk, WalkFrame

__all__ = [
    "RoomPlacement",
    "place_walks_in_room",
    "plan_in_frame",
    "registered_to_first",
    "walks_on_plan_grid",
]


@dataclass(frozen=True, slots=True)
class RoomPlacement:
    """Where a plan of a room's walks lies in the room.

    Attributes
    ----------
    plan_to_room : the plan's frame (its first walk's) to the room frame.
    walk_to_room : per walk, its frame to the room frame as the plan placed it, or ``None`` where
        the walk keeps the transform it has (a walk the plan did not fuse, whose registered pose is
        only a guess, and the first walk of a room that is not georeferenced).
    """

    plan_to_room: RigidTransform
    walk_to_room: tuple[RigidTransform | None, ...]


def registered_to_first(plan: Plan, walks: Sequence[Walk]) -> tuple[RigidTransform | None, ...]:
    """Each walk's frame to the plan's (first walk's) frame, as the plan registered it.

    Parameters
    ----------
    plan : a plan of ``walks`` (:func:`w2m_core.pipeline.plan_walks`), in the frame of ``walks[0]``.
    walks : the walks that went in, in order, each in its own frame.

    Returns
    -------
    tuple
        Per walk, the rigid transform fitted from its own samples to where the plan registered them
        (:func:`w2m_core.grid.walks_in_first_frame`), or ``None`` for a walk the plan did not fuse
        (its registered pose is only a guess); all ``None`` for a plan that holds no registered walks.

    Raises
    ------
    InvalidInputError
        If the number of walks is not the plan's.
    """
    if len(walks) != plan.n_walks:
        raise InvalidInputError(f"the plan is of {plan.n_walks} walks but {len(walks)} were given")
    if not len(plan.walks_grid) == len(walks) > 1:
        return (None,) * len(walks)
    left_out = set() if plan.registration is None else set(plan.registration.walks_not_fused)
    fitted = walks_in_first_frame(plan.transform, walks, plan.walks_grid)
    return tuple(None if k in left_out else f for k, f in enumerate(fitted))


def place_walks_in_room(
    frames: Sequence[WalkFrame],
    to_first: Sequence[RigidTransform | None] | None = None,
    georef: Georeference | None = None,
) -> RoomPlacement:
    """Where a plan of a room's walks, and those walks, lie in the room frame.

    Parameters
    ----------
    frames : the frames of the walks that went into the plan, in order (the first is the plan's);
        ``to_room`` is where each lies in the room so far.
    to_first : per walk, its frame to the first walk's frame as the plan registered it
        (:func:`registered_to_first`), ``None`` to leave a walk where it is; ``None``: every walk.
    georef : the room's georeference, if it has one. A first walk that carries a geo anchor (a
        lon/lat trajectory) is then placed in the room through it (:meth:`Georeference.frame_of`)
        rather than by its ``to_room``.

    Returns
    -------
    RoomPlacement
        The plan's frame in the room (the first walk's ``to_room``, new or as it was), and each
        walk's new ``to_room``: the first walk's composed with the walk's ``to_first``.

    Raises
    ------
    InvalidInputError
        If no frame is given, or ``to_first`` does not have one entry per frame.
    """
    if not frames:
        raise InvalidInputError("no walk frame given; a plan has at least one walk")
    if to_first is not None and len(to_first) != len(frames):
        raise InvalidInputError(f"{len(to_first)} registrations for {len(frames)} walks; give one per walk")
    first = frames[0]
    to_room = first.to_room
    placed: list[RigidTransform | None] = [None] * len(frames)
    if georef is not None and first.anchor is not None:  # a lon/lat walk in a georeferenced room
        to_room = georef.frame_of(first.anchor)
        placed[0] = to_room
    for k, f in enumerate(to_first or ()):
        if k > 0 and f is not None:
            placed[k] = to_room.compose(f)
    return RoomPlacement(to_room, tuple(placed))


def plan_in_frame(plan: Plan, to_frame: RigidTransform) -> Plan:
    """The plan moved into another frame; the identity returns ``plan`` itself.

    Its geometry goes through ``to_frame``; its grid transform is then from the new frame
    (``plan.transform`` after the inverse of ``to_frame``).

    Parameters
    ----------
    plan : a plan in its walk's frame.
    to_frame : that frame to the target frame (for a room: :attr:`RoomPlacement.plan_to_room`).
    """
    if to_frame.is_identity:
        return plan
    m = to_frame.shapely_coefficients()
    footprint = cast("Polygon", affinity.affine_transform(plan.footprint, m))
    doors = tuple(cast("LineString", affinity.affine_transform(d, m)) for d in plan.doors)
    furniture = [cast("Polygon", affinity.affine_transform(p, m)) for p in plan.furniture.geoms]
    return Plan(
        footprint=footprint,
        doors=doors,
        furniture=MultiPolygon(furniture),
        footprint_confidence=plan.footprint_confidence,
        door_confidences=plan.door_confidences,
        furniture_confidences=plan.furniture_confidences,
        grid=plan.grid,
        transform=plan.transform.compose(to_frame.inverse()),
        model_version=plan.model_version,
        n_walks=plan.n_walks,
        confidence=plan.confidence,
        walks_grid=plan.walks_grid,
        registration=plan.registration,
        extra=dict(plan.extra),
    )


def walks_on_plan_grid(plan: Plan, walks: Sequence[FramedWalk]) -> tuple[Walk, ...]:
    """Walks on the grid of a plan stored in their room's frame (for drawing them with it).

    Parameters
    ----------
    plan : a plan in the room frame (``plan.transform``: room to grid).
    walks : walks in their own frames, each placed in the room by its ``frame.to_room``.

    Returns
    -------
    The walks' samples in the plan's grid frame, metres, same times.
    """
    return tuple(Walk(w.walk.t_s, plan.transform.apply(w.frame.to_room.apply(w.walk.xy_m))) for w in walks)
