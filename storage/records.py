"""What the repository returns: small frozen records around the core's types (never ORM rows)."""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from w2m_core.types import FramedWalk, GeoAnchor, Plan, RigidTransform, Walk, WalkFrame

__all__ = [
    "BlobSweep",
    "BuildingInfo",
    "ForgetReport",
    "PlanSummary",
    "PlanToSave",
    "RecordingInfo",
    "RecordingStatus",
    "RoomInfo",
    "SavedPlan",
    "StoredPlan",
    "StoredWalk",
]

RecordingStatus = Literal["accepted", "quarantined"]


@dataclass(frozen=True, slots=True)
class BuildingInfo:
    """A building of a site, with how many rooms it has and how many of them are georeferenced."""

    site: str
    building: str
    n_rooms: int
    n_georeferenced: int


@dataclass(frozen=True, slots=True)
class RoomInfo:
    """A room. ``heading_deg`` is the bearing of the room frame's +y axis, clockwise from north."""

    room_key: str
    anchor_lon_deg: float | None = None
    anchor_lat_deg: float | None = None
    heading_deg: float | None = None
    needs_replan: bool = False
    site: str | None = None
    building: str | None = None

    @property
    def is_georeferenced(self) -> bool:
        """Whether the room has an anchor (and so WGS84 geometry)."""
        return self.anchor_lon_deg is not None and self.anchor_lat_deg is not None


@dataclass(frozen=True, slots=True)
class RecordingInfo:
    """A raw upload. ``contributor_id`` is the pseudonym (keyed hash), never the raw device id.

    ``created`` is False when the same bytes had been stored before, by another run (the earlier
    record is returned); see :meth:`~storage.repository.Repository.ingest_recording`.
    """

    recording_id: int
    room_key: str
    sha256: str
    format: str
    size_bytes: int
    uploaded_at: dt.datetime
    contributor_id: str
    status: RecordingStatus
    error: str | None = None
    created: bool = True


@dataclass(frozen=True, slots=True, eq=False)
class StoredWalk:
    """A processed walk of a recording.

    Attributes
    ----------
    walk_id, recording_id, room_key, walk_index : identity.
    walk : the trajectory in its own (walk) frame.
    frame : what is known of that frame: north-up, its geo anchor, and ``to_room``, the walk frame to
        the room frame.
    trim_start_s, trim_end_s : the part of the recording kept, seconds on its clock.
    odometry : free-form details of the odometry (JSON).
    """

    walk_id: int
    recording_id: int
    room_key: str
    walk_index: int
    walk: Walk
    frame: WalkFrame = WalkFrame()
    trim_start_s: float | None = None
    trim_end_s: float | None = None
    odometry: dict[str, Any] = field(default_factory=dict)

    @property
    def to_room(self) -> RigidTransform:
        """The walk frame to the room frame (``frame.to_room``)."""
        return self.frame.to_room

    @property
    def anchor(self) -> GeoAnchor | None:
        """The WGS84 origin of the walk's frame, for a georeferenced (lon/lat) walk; else ``None``."""
        return self.frame.anchor

    @property
    def framed(self) -> FramedWalk:
        """The walk with its frame, as planning takes it (:func:`w2m_core.pipeline.plan_many`)."""
        return FramedWalk(self.walk, self.frame)


@dataclass(frozen=True, slots=True)
class PlanToSave:
    """One room's plan to store with :meth:`storage.repository.Repository.save_plans`.

    The arguments of :meth:`~storage.repository.Repository.save_plan` but the parameter hash.
    """

    room_key: str
    plan: Plan
    walk_ids: Sequence[int]
    walk_frames: Sequence[RigidTransform | None] | None = None


@dataclass(frozen=True, slots=True)
class SavedPlan:
    """The outcome of :meth:`storage.repository.Repository.save_plan`.

    ``created`` is False when the current version already had the same inputs (nothing written).
    """

    room_key: str
    plan_id: int
    version: int
    created: bool


@dataclass(frozen=True, slots=True)
class PlanSummary:
    """The plain columns of one floor-plan version (what the analyst views show)."""

    room_key: str
    plan_id: int
    version: int
    created_at: dt.datetime
    model_version: str
    param_hash: str
    n_walks: int
    area_m2: float
    n_doors: int
    furniture_area_m2: float
    mean_confidence: float
    has_erased_inputs: bool


@dataclass(frozen=True, slots=True, eq=False)
class StoredPlan:
    """A floor-plan version with its plan in the room frame (``plan.transform``: room to grid).

    ``walk_ids`` are in input order; an erased walk shows as ``None``. ``plan.walks_grid`` is empty.
    """

    summary: PlanSummary
    plan: Plan
    walk_ids: tuple[int | None, ...]

    @property
    def version(self) -> int:
        """The version number (1, 2, 3 ...)."""
        return self.summary.version


@dataclass(frozen=True, slots=True)
class ForgetReport:
    """What :meth:`storage.repository.Repository.forget_contributor` removed.

    ``rooms`` are the room keys marked for re-planning; ``superseded_plan_ids`` are the plan versions
    that used the erased walks (kept until a re-plan supersedes them, flagged ``has_erased_inputs``).
    """

    contributor_id: str
    n_recordings: int
    n_walks: int
    n_blobs: int
    rooms: tuple[str, ...]
    superseded_plan_ids: tuple[int, ...]
    n_orphan_blobs: int = 0


@dataclass(frozen=True, slots=True)
class BlobSweep:
    """What a sweep of the blob store found (:meth:`storage.repository.Repository.sweep_blobs`).

    ``orphans`` are blobs no recording row names (left by a killed run or a full disk, or erased
    bytes whose file removal was interrupted); those of erased recordings, and the others once older
    than the sweep's grace period, are ``removed`` (unless it was a dry run). ``young_orphans`` were
    too new to remove (an ingest may be about to commit them). ``missing`` are the recordings whose
    blob is gone (data lost: restore it from a backup).
    """

    n_blobs: int
    n_referenced: int
    orphans: tuple[str, ...]
    removed: tuple[str, ...]
    young_orphans: tuple[str, ...]
    missing: tuple[int, ...]
    dry_run: bool
