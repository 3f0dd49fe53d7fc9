"""The database schema (SQLAlchemy 2 declarative models); ``migrations/`` creates it.

Only the repository (:mod:`storage.repository`) uses these rows; everything else gets the core's
typed objects. Geometry columns are :class:`storage.columns.Geometry` (PostGIS on PostgreSQL, WKB on
SQLite); array columns are :class:`storage.columns.CompressedArray`. Indexes with
``info={"dialects": (...)}`` exist only on those backends (the GiST indexes).
"""

from __future__ import annotations

import datetime as dt
from typing import Any

from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry
from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    String,
    Text,
    UniqueConstraint,
    false,
    true,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from storage.columns import CompressedArray, Geometry, UTCDateTime

__all__ = [
    "NAMING_CONVENTION",
    "Base",
    "Building",
    "ConfidenceGridRow",
    "FloorPlanRow",
    "PlanDoorRow",
    "PlanFurnitureRow",
    "PlanWalkRow",
    "RecordingRow",
    "RoomRow",
    "Site",
    "WalkRow",
]

NAMING_CONVENTION = {
    "ix": "ix_%(table_name)s_%(column_0_N_name)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}

PG_ONLY = {"dialects": ("postgresql",)}


def _now() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


class Base(DeclarativeBase):
    """Declarative base with the constraint naming convention."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)


class Site(Base):
    """A site (a campus, a mall)."""

    __tablename__ = "sites"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    created_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class Building(Base):
    """A building of a site."""

    __tablename__ = "buildings"
    __table_args__ = (UniqueConstraint("site_id", "name"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    site_id: Mapped[int] = mapped_column(ForeignKey("sites.id", ondelete="CASCADE"))
    name: Mapped[str] = mapped_column(String(200))
    created_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class RoomRow(Base):
    """A room, named by the uploading app's room key; optionally georeferenced.

    ``heading_deg`` is the compass bearing (clockwise from true north) of the room frame's +y axis;
    the room frame's origin lies at (``anchor_lon_deg``, ``anchor_lat_deg``).
    """

    __tablename__ = "rooms"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    room_key: Mapped[str] = mapped_column(String(200), unique=True)
    building_id: Mapped[int | None] = mapped_column(ForeignKey("buildings.id", ondelete="SET NULL"))
    anchor_lon_deg: Mapped[float | None] = mapped_column(Float)
    anchor_lat_deg: Mapped[float | None] = mapped_column(Float)
    heading_deg: Mapped[float | None] = mapped_column(Float)
    needs_replan: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class RecordingRow(Base):
    """A raw upload, kept content-addressed in the blob store under its sha256.

    ``requeued_at`` is set on a quarantined recording that ``w2m requeue`` sent back: the next ingest
    reads its file again and stores the new outcome in this row. ``ingest_run`` names the ingest run
    that stored the row's outcome (a token of the run), so that a run counts only what it did itself.
    """

    __tablename__ = "recordings"
    __table_args__ = (
        CheckConstraint("status IN ('accepted', 'quarantined')", name="status"),
        Index(None, "room_id"),
        Index(None, "contributor_id"),
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    sha256: Mapped[str] = mapped_column(String(64), unique=True)
    room_id: Mapped[int] = mapped_column(ForeignKey("rooms.id", ondelete="CASCADE"))
    format: Mapped[str] = mapped_column(String(32))
    size_bytes: Mapped[int] = mapped_column(BigInteger)
    uploaded_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)
    contributor_id: Mapped[str] = mapped_column(String(64))
    status: Mapped[str] = mapped_column(String(16), default="accepted")
    error: Mapped[str | None] = mapped_column(Text)
    requeued_at: Mapped[dt.datetime | None] = mapped_column(UTCDateTime())
    ingest_run: Mapped[str | None] = mapped_column(String(32))


class WalkRow(Base):
    """A processed trajectory of a recording and its frame (:class:`w2m_core.types.WalkFrame`).

    ``north_up`` and the geo anchor (``anchor_lon_deg``, ``anchor_lat_deg``, both NULL for a walk
    in a local frame) are what the recording said of the walk's frame; ``to_room_*`` its rigid
    transform into the room frame.
    """

    __tablename__ = "walks"
    __table_args__ = (UniqueConstraint("recording_id", "walk_index"), Index(None, "room_id"))
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    recording_id: Mapped[int] = mapped_column(ForeignKey("recordings.id", ondelete="CASCADE"))
    room_id: Mapped[int] = mapped_column(ForeignKey("rooms.id", ondelete="CASCADE"))
    walk_index: Mapped[int] = mapped_column(Integer, default=0)
    t_s: Mapped[NDArray[Any]] = mapped_column(CompressedArray())
    xy_m: Mapped[NDArray[Any]] = mapped_column(CompressedArray())
    n_samples: Mapped[int] = mapped_column(Integer)
    length_m: Mapped[float] = mapped_column(Float)
    duration_s: Mapped[float] = mapped_column(Float)
    trim_start_s: Mapped[float | None] = mapped_column(Float)
    trim_end_s: Mapped[float | None] = mapped_column(Float)
    odometry: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    north_up: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    anchor_lon_deg: Mapped[float | None] = mapped_column(Float)
    anchor_lat_deg: Mapped[float | None] = mapped_column(Float)
    to_room_rotation_rad: Mapped[float] = mapped_column(Float, default=0.0)
    to_room_pivot_walk_x_m: Mapped[float] = mapped_column(Float, default=0.0)
    to_room_pivot_walk_y_m: Mapped[float] = mapped_column(Float, default=0.0)
    to_room_pivot_room_x_m: Mapped[float] = mapped_column(Float, default=0.0)
    to_room_pivot_room_y_m: Mapped[float] = mapped_column(Float, default=0.0)
    created_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class FloorPlanRow(Base):
    """One version of a room's floor plan.

    Geometry in room-local metres and, when the room is georeferenced, in WGS84 (with its lon/lat
    bounding box and centroid).
    """

    __tablename__ = "floor_plans"
    __table_args__ = (
        UniqueConstraint("room_id", "version"),
        Index(None, "min_lon_deg", "min_lat_deg"),
        Index(None, "footprint_wgs84", postgresql_using="gist", info=PG_ONLY),
        Index(None, "footprint", postgresql_using="gist", info=PG_ONLY),
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    room_id: Mapped[int] = mapped_column(ForeignKey("rooms.id", ondelete="CASCADE"))
    version: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)
    model_version: Mapped[str] = mapped_column(String(200))
    param_hash: Mapped[str] = mapped_column(String(64))
    inputs_hash: Mapped[str] = mapped_column(String(64))
    n_walks: Mapped[int] = mapped_column(Integer)
    has_erased_inputs: Mapped[bool] = mapped_column(Boolean, default=False)
    footprint: Mapped[BaseGeometry] = mapped_column(Geometry(0))
    footprint_wgs84: Mapped[BaseGeometry | None] = mapped_column(Geometry(4326))
    footprint_wkt: Mapped[str] = mapped_column(Text)
    footprint_geojson: Mapped[str] = mapped_column(Text)
    footprint_lonlat_geojson: Mapped[str | None] = mapped_column(Text)
    min_lon_deg: Mapped[float | None] = mapped_column(Float)
    min_lat_deg: Mapped[float | None] = mapped_column(Float)
    max_lon_deg: Mapped[float | None] = mapped_column(Float)
    max_lat_deg: Mapped[float | None] = mapped_column(Float)
    centroid_lon_deg: Mapped[float | None] = mapped_column(Float)
    centroid_lat_deg: Mapped[float | None] = mapped_column(Float)
    area_m2: Mapped[float] = mapped_column(Float)
    n_doors: Mapped[int] = mapped_column(Integer)
    furniture_area_m2: Mapped[float] = mapped_column(Float)
    mean_confidence: Mapped[float] = mapped_column(Float)
    footprint_confidence: Mapped[float] = mapped_column(Float)
    extra: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)


class _PlanFeatureColumns:
    """The columns every feature table of a plan version shares (a declarative mixin).

    A table adds its index column (``sort_order=-1``: second in the primary key) and its size
    column (``sort_order=1``), so that the columns stand in the order of the migrations:
    ``plan_id``, index, ``geom`` ... ``lonlat_geojson``, size, ``confidence``.
    """

    plan_id: Mapped[int] = mapped_column(
        ForeignKey("floor_plans.id", ondelete="CASCADE"), primary_key=True, sort_order=-2
    )
    geom: Mapped[BaseGeometry] = mapped_column(Geometry(0))
    geom_wgs84: Mapped[BaseGeometry | None] = mapped_column(Geometry(4326))
    wkt: Mapped[str] = mapped_column(Text)
    geojson: Mapped[str] = mapped_column(Text)
    lonlat_geojson: Mapped[str | None] = mapped_column(Text)
    confidence: Mapped[float] = mapped_column(Float, sort_order=2)


class PlanDoorRow(_PlanFeatureColumns, Base):
    """A door of a floor-plan version (a straight segment on the footprint boundary)."""

    __tablename__ = "plan_doors"
    door_index: Mapped[int] = mapped_column(Integer, primary_key=True, sort_order=-1)
    width_m: Mapped[float] = mapped_column(Float, sort_order=1)


class PlanFurnitureRow(_PlanFeatureColumns, Base):
    """A furniture polygon of a floor-plan version."""

    __tablename__ = "plan_furniture"
    furniture_index: Mapped[int] = mapped_column(Integer, primary_key=True, sort_order=-1)
    area_m2: Mapped[float] = mapped_column(Float, sort_order=1)


class PlanWalkRow(Base):
    """The walks that went into a floor-plan version and how each was registered to the first.

    ``walk_id`` is NULL once a walk is erased. For a plan of several walks,
    ``registration_score`` and ``registration_margin`` (NULL: the first walk, or a walk that was not
    registered) and ``fused`` (whether its evidence was used) are its
    :class:`w2m_core.types.RoomRegistration`; a plan of one walk has a NULL score.
    """

    __tablename__ = "plan_walks"
    __table_args__ = (Index(None, "walk_id"),)
    plan_id: Mapped[int] = mapped_column(ForeignKey("floor_plans.id", ondelete="CASCADE"), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    walk_id: Mapped[int | None] = mapped_column(ForeignKey("walks.id", ondelete="SET NULL"))
    registration_score: Mapped[float | None] = mapped_column(Float)
    registration_margin: Mapped[float | None] = mapped_column(Float)
    fused: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())


class ErasedRecordingRow(Base):
    """A tombstone: the content hash of a recording that ``w2m forget`` erased.

    It holds no personal data (the sha256 of bytes that are gone), and ingest skips any file with
    this hash for ever, so an inbox that still holds the file never brings it back.
    """

    __tablename__ = "erased_recordings"
    sha256: Mapped[str] = mapped_column(String(64), primary_key=True)
    erased_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class ErasedContributorRow(Base):
    """A tombstone: the pseudonymous id (keyed hash) of a contributor that ``w2m forget`` erased.

    Ingest takes no later upload of this contributor either; only the pseudonym is kept.
    """

    __tablename__ = "erased_contributors"
    contributor_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    erased_at: Mapped[dt.datetime] = mapped_column(UTCDateTime(), default=_now)


class ConfidenceGridRow(Base):
    """The labelled grid of a floor-plan version and its per-cell / per-segment probabilities.

    The room-to-grid transform is ``p_grid = R(rotation_rad) (p_room - pivot_room) + pivot_grid``.
    The probability columns are NULL when the method gave none.
    """

    __tablename__ = "confidence_grids"
    plan_id: Mapped[int] = mapped_column(ForeignKey("floor_plans.id", ondelete="CASCADE"), primary_key=True)
    n_cells: Mapped[int] = mapped_column(Integer)
    cell_size_m: Mapped[float] = mapped_column(Float)
    rotation_rad: Mapped[float] = mapped_column(Float)
    pivot_room_x_m: Mapped[float] = mapped_column(Float)
    pivot_room_y_m: Mapped[float] = mapped_column(Float)
    pivot_grid_x_m: Mapped[float] = mapped_column(Float)
    pivot_grid_y_m: Mapped[float] = mapped_column(Float)
    cells: Mapped[NDArray[Any]] = mapped_column(CompressedArray())
    seg_h: Mapped[NDArray[Any]] = mapped_column(CompressedArray())
    seg_v: Mapped[NDArray[Any]] = mapped_column(CompressedArray())
    interior_prob: Mapped[NDArray[Any] | None] = mapped_column(CompressedArray())
    furniture_prob: Mapped[NDArray[Any] | None] = mapped_column(CompressedArray())
    door_prob_h: Mapped[NDArray[Any] | None] = mapped_column(CompressedArray())
    door_prob_v: Mapped[NDArray[Any] | None] = mapped_column(CompressedArray())
