"""What is known of a walk's frame, carried with the walk."""

from __future__ import annotations

from dataclasses import dataclass

from w2m_core.errors import InvalidInputError
from w2m_core.types._geo import GeoAnchor
from w2m_core.types._transform import RigidTransform
from w2m_core.types._walk import Walk


@dataclass(frozen=True, slots=True)
class WalkFrame:
    """The facts of a walk's own frame that planning and storage use.

    Attributes
    ----------
    north_up : the frame has x east and y north (dead reckoning headed by the Android rotation vector
        or an IMU table's orientation, or a lon/lat trajectory), so its heading is comparable with
        other north-up walks' (:func:`w2m_core.fusion.fuse_walks`); ``False`` for local trajectories
        and gyroscope-only headings, whose rotation is arbitrary.
    anchor : the WGS84 point at the frame's origin (x east, y north, metres) for a georeferenced
        walk (a ``lon_deg, lat_deg`` trajectory), else ``None``; an anchored walk is north-up.
    to_room : the walk's frame to its room's frame: the identity for a walk not yet placed in a
        room (the first walk of a room sets the room frame), else as its room's plan registered it.
    """

    north_up: bool = False
    anchor: GeoAnchor | None = None
    to_room: RigidTransform = RigidTransform()

    def __post_init__(self) -> None:
        if self.anchor is not None and not self.north_up:
            raise InvalidInputError("a walk with a geo anchor has an east/north frame; set north_up=True")


@dataclass(frozen=True, slots=True, eq=False)
class FramedWalk:
    """A walk in its own frame, with what is known of that frame.

    Attributes
    ----------
    walk : the trajectory, metres in its own frame.
    frame : its :class:`WalkFrame`.
    """

    walk: Walk
    frame: WalkFrame = WalkFrame()


def framed(walk: Walk | FramedWalk) -> FramedWalk:
    """``walk`` as a :class:`FramedWalk`.

    A bare :class:`Walk` gets the default frame: not north-up, no anchor, not placed in a room.
    """
    return walk if isinstance(walk, FramedWalk) else FramedWalk(walk)
