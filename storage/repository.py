"""The repository: the core's typed objects in and out, SQL inside; ``flows/`` never writes SQL.

Versioning rules
----------------
- :meth:`Repository.save_plan` writes a new version (1, 2, 3 ...) of a room's plan only when the set of
  walks, the model version or the parameter hash differs from the current (newest) version; the same
  inputs again write nothing and return the current version (``created=False``).
- Old versions stay. Each plan (its row, doors, furniture, walk links and grids) is written in one
  transaction, so a crash leaves either the whole plan or nothing.
- Concurrent writers of one room: the room row is locked (``SELECT ... FOR UPDATE``) on PostgreSQL, and
  SQLite write transactions start with ``BEGIN IMMEDIATE``; on top of that a unique constraint on
  ``(room_id, version)`` with a retry turns any remaining race into the next version, never an error.

Frames
------
A plan comes from the core in the frame of its first walk; it is stored in the room frame (through that
walk's ``to_room`` transform) and comes back in the room frame. Georeferenced rooms also get WGS84
geometry (see :mod:`storage.geo`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import json
import logging
import random
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from sqlalchemy import Engine, Select, delete, exists, func, insert, or_, select, update
from sqlalchemy.exc import DBAPIError, IntegrityError, OperationalError
from sqlalchemy.orm import Session, aliased

from storage.blobs import LocalBlobStore
from storage.engine import make_engine
from storage.geo import Georeference, to_geojson_text, to_wkt_text
from storage.migrate import ensure_schema
from storage.records import (
    ForgetReport,
    PlanSummary,
    RecordingInfo,
    RecordingStatus,
    RoomInfo,
    SavedPlan,
    StoredPlan,
    StoredWalk,
    walk_anchor,
)
from storage.schema import (
    Building,
    ConfidenceGridRow,
    FloorPlanRow,
    PlanDoorRow,
    PlanFurnitureRow,
    PlanWalkRow,
    RecordingRow,
    RoomRow,
    Site,
    WalkRow,
)
from storage.settings import StorageSettings, get_settings
from w2m_core.errors import InvalidInputError, StorageError
from w2m_core.types import CellConfidence, FloorPlanGrid, Plan, RigidTransform, Walk

__all__ = ["Repository", "hash_params", "mean_confidence"]

log = logging.getLogger(__name__)

_RETRY_SQLSTATES = {"40001", "40P01"}  # serialization failure, deadlock
_MAX_ROOM_EXTENT_DEG = 0.05
"""Upper bound on a room's longitude extent (about 3.8 km at the equator) for SQLite box queries."""


def hash_params(params: Any) -> str:
    """A stable sha256 of run parameters (a dataclass, a pydantic model, a dict or ``None``).

    >>> hash_params({"b": 1, "a": 2}) == hash_params({"a": 2, "b": 1})
    True
    """
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        obj: Any = dataclasses.asdict(params)
    elif hasattr(params, "model_dump"):
        obj = params.model_dump(mode="json")
    else:
        obj = params
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def mean_confidence(plan: Plan) -> float:
    """The plan's mean confidence: the mean over its footprint, door and furniture confidences."""
    confs = (plan.footprint_confidence, *plan.door_confidences, *plan.furniture_confidences)
    return float(np.mean(confs))


def _inputs_hash(walk_ids: Sequence[int], model_version: str, param_hash: str) -> str:
    text = json.dumps(
        {"walks": sorted(walk_ids), "model": model_version, "params": param_hash}, sort_keys=True
    )
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _jsonable_extra(extra: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in extra.items():
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        try:
            json.dumps(v, allow_nan=False)
        except (TypeError, ValueError):
            continue
        out[str(k)] = v
    return out


@dataclasses.dataclass(frozen=True, slots=True)
class _Geo:
    """Geometry of one feature, ready for its row."""

    local: BaseGeometry
    wgs84: BaseGeometry | None
    wkt: str
    geojson: str
    lonlat_geojson: str | None


def _geo(g: BaseGeometry, georef: Georeference | None) -> _Geo:
    w = georef.local_to_wgs84(g) if georef is not None else None
    return _Geo(
        g,
        w,
        to_wkt_text(g),
        to_geojson_text(g),
        None if w is None else to_geojson_text(w, digits=8),
    )


def _grid_row(plan: Plan, room_to_grid: RigidTransform) -> ConfidenceGridRow:
    """The grid row of a plan (labels, probabilities, room-to-grid transform)."""
    conf = plan.confidence
    return ConfidenceGridRow(
        n_cells=plan.grid.n_cells,
        cell_size_m=float(plan.grid.cell_size_m),
        rotation_rad=float(room_to_grid.rotation_rad),
        pivot_room_x_m=float(room_to_grid.pivot_from_m[0]),
        pivot_room_y_m=float(room_to_grid.pivot_from_m[1]),
        pivot_grid_x_m=float(room_to_grid.pivot_to_m[0]),
        pivot_grid_y_m=float(room_to_grid.pivot_to_m[1]),
        cells=plan.grid.cells,
        seg_h=plan.grid.seg_h,
        seg_v=plan.grid.seg_v,
        interior_prob=None if conf is None else conf.interior_prob,
        furniture_prob=None if conf is None else conf.furniture_prob,
        door_prob_h=None if conf is None else conf.door_prob_h,
        door_prob_v=None if conf is None else conf.door_prob_v,
    )


def _room_info(room: RoomRow, site: str | None = None, building: str | None = None) -> RoomInfo:
    return RoomInfo(
        room_key=room.room_key,
        anchor_lon_deg=room.anchor_lon_deg,
        anchor_lat_deg=room.anchor_lat_deg,
        heading_deg=room.heading_deg,
        needs_replan=bool(room.needs_replan),
        site=site,
        building=building,
    )


def _georef(room: RoomRow) -> Georeference | None:
    if room.anchor_lon_deg is None or room.anchor_lat_deg is None:
        return None
    return Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)


def _summary(row: FloorPlanRow, room_key: str) -> PlanSummary:
    return PlanSummary(
        room_key=room_key,
        plan_id=row.id,
        version=row.version,
        created_at=row.created_at,
        model_version=row.model_version,
        param_hash=row.param_hash,
        n_walks=row.n_walks,
        area_m2=row.area_m2,
        n_doors=row.n_doors,
        furniture_area_m2=row.furniture_area_m2,
        mean_confidence=row.mean_confidence,
        has_erased_inputs=bool(row.has_erased_inputs),
    )


def _recording_info(rec: RecordingRow, room_key: str, created: bool = True) -> RecordingInfo:
    status: RecordingStatus = "quarantined" if rec.status == "quarantined" else "accepted"
    return RecordingInfo(
        recording_id=rec.id,
        room_key=room_key,
        sha256=rec.sha256,
        format=rec.format,
        size_bytes=rec.size_bytes,
        uploaded_at=rec.uploaded_at,
        contributor_id=rec.contributor_id,
        status=status,
        error=rec.error,
        created=created,
    )


def _to_room_columns(t: RigidTransform) -> dict[str, float]:
    return {
        "to_room_rotation_rad": float(t.rotation_rad),
        "to_room_pivot_walk_x_m": float(t.pivot_from_m[0]),
        "to_room_pivot_walk_y_m": float(t.pivot_from_m[1]),
        "to_room_pivot_room_x_m": float(t.pivot_to_m[0]),
        "to_room_pivot_room_y_m": float(t.pivot_to_m[1]),
    }


def _walk_row(
    rec: RecordingRow,
    walk_index: int,
    walk: Walk,
    trim_start_s: float | None,
    trim_end_s: float | None,
    odometry: dict[str, Any],
    to_room: RigidTransform,
) -> WalkRow:
    return WalkRow(
        recording_id=rec.id,
        room_id=rec.room_id,
        walk_index=walk_index,
        t_s=walk.t_s,
        xy_m=walk.xy_m,
        n_samples=walk.n_samples,
        length_m=walk.length_m,
        duration_s=walk.duration_s,
        trim_start_s=trim_start_s,
        trim_end_s=trim_end_s,
        odometry=odometry,
        **_to_room_columns(to_room),
    )


def _is_version_clash(exc: IntegrityError) -> bool:
    msg = str(exc.orig)
    return "uq_floor_plans_room_id_version" in msg or "floor_plans.room_id, floor_plans.version" in msg


def _is_transient(exc: DBAPIError) -> bool:
    code = getattr(exc.orig, "sqlstate", None)
    return code in _RETRY_SQLSTATES or "database is locked" in str(exc.orig)


class Repository:
    """Rooms, recordings, walks and floor-plan versions in one database and a blob store.

    Parameters
    ----------
    engine : a SQLAlchemy engine (:func:`storage.engine.make_engine`); its schema must be at head
        (:meth:`open` upgrades an empty database).
    blobs : where raw uploads go.
    contributor_key : the secret of the keyed hash that turns device ids into contributor ids.
    max_retries : attempts of a plan write that loses a race before giving up.
    """

    def __init__(
        self, engine: Engine, blobs: LocalBlobStore, contributor_key: bytes, *, max_retries: int = 8
    ) -> None:
        if len(contributor_key) < 16:
            raise StorageError("the contributor key must be at least 16 bytes")
        self.engine = engine
        self.blobs = blobs
        self._key = contributor_key
        self.max_retries = max_retries
        self._postgres = engine.dialect.name == "postgresql"

    # ------------------------------------------------------------------ set-up
    @classmethod
    def open(cls, settings: StorageSettings | None = None, *, upgrade_empty: bool = True) -> Repository:
        """The repository of the settings (default: from the environment), its schema checked.

        An empty database is upgraded to the newest schema (``upgrade_empty``); one that is behind
        raises :class:`~w2m_core.errors.StorageError` asking for ``w2m db upgrade``.
        """
        s = settings or get_settings()
        engine = make_engine(s.resolved_database_url())
        if upgrade_empty:
            ensure_schema(engine)
        return cls(engine, LocalBlobStore(s.resolved_blob_root()), s.contributor_key_bytes())

    def close(self) -> None:
        """Release the engine's connections."""
        self.engine.dispose()

    def __enter__(self) -> Repository:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _read(self) -> Iterator[Session]:
        with Session(self.engine, expire_on_commit=False) as s, s.begin():
            yield s

    @contextmanager
    def _write(self) -> Iterator[Session]:
        try:
            with self.engine.connect() as conn:
                conn.execution_options(w2m_write=True)
                with Session(bind=conn, expire_on_commit=False) as s, s.begin():
                    yield s
        except OperationalError as exc:
            if _is_transient(exc):
                raise
            raise StorageError(f"the database failed: {exc.orig}") from exc

    def pseudonymise(self, contributor: str) -> str:
        """The pseudonymous contributor id of a raw device id or name (HMAC-SHA256, hex)."""
        if not contributor:
            raise InvalidInputError("the contributor id is empty")
        return hmac.new(self._key, contributor.encode("utf-8"), hashlib.sha256).hexdigest()

    # ------------------------------------------------------------------ rooms
    def ensure_room(
        self,
        room_key: str,
        georef: Georeference | None = None,
        *,
        site: str | None = None,
        building: str | None = None,
    ) -> RoomInfo:
        """The room ``room_key``, created when new; ``georef``/``building`` update it when given."""
        if not room_key or len(room_key) > 200:
            raise InvalidInputError(f"room key {room_key!r} must be 1 to 200 characters")
        if building is not None and site is None:
            raise InvalidInputError("a building needs its site; pass site= as well")
        for attempt in range(self.max_retries):
            try:
                with self._write() as s:
                    room = s.scalars(select(RoomRow).where(RoomRow.room_key == room_key)).one_or_none()
                    if room is None:
                        room = RoomRow(room_key=room_key, needs_replan=False)
                        s.add(room)
                    if georef is not None:
                        if (room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg) != (
                            georef.anchor_lon_deg,
                            georef.anchor_lat_deg,
                            georef.heading_deg,
                        ) and room.id is not None:
                            room.needs_replan = True  # stored WGS84 geometry is stale
                        room.anchor_lon_deg = georef.anchor_lon_deg
                        room.anchor_lat_deg = georef.anchor_lat_deg
                        room.heading_deg = georef.heading_deg
                    if building is not None and site is not None:
                        room.building_id = self._building_id(s, site, building)
                    s.flush()
                    return _room_info(room, site, building)
            except IntegrityError:
                if attempt == self.max_retries - 1:
                    raise
            except OperationalError as exc:
                if not _is_transient(exc) or attempt == self.max_retries - 1:
                    raise StorageError(f"the database failed: {exc.orig}") from exc
        raise StorageError(f"could not create room {room_key!r}")  # pragma: no cover

    @staticmethod
    def _building_id(s: Session, site: str, building: str) -> int:
        site_row = s.scalars(select(Site).where(Site.name == site)).one_or_none()
        if site_row is None:
            site_row = Site(name=site)
            s.add(site_row)
            s.flush()
        b = s.scalars(
            select(Building).where(Building.site_id == site_row.id, Building.name == building)
        ).one_or_none()
        if b is None:
            b = Building(site_id=site_row.id, name=building)
            s.add(b)
            s.flush()
        return b.id

    def get_room(self, room_key: str) -> RoomInfo:
        """The room ``room_key``.

        Raises
        ------
        InvalidInputError
            There is no such room.
        """
        with self._read() as s:
            return _room_info(self._room(s, room_key))

    @staticmethod
    def _room(s: Session, room_key: str, *, lock: bool = False) -> RoomRow:
        q = select(RoomRow).where(RoomRow.room_key == room_key)
        if lock:
            q = q.with_for_update()
        room = s.scalars(q).one_or_none()
        if room is None:
            raise InvalidInputError(f"no room {room_key!r} in the database; add it with ensure_room first")
        return room

    def rooms_to_replan(self, model_version: str, param_hash: str) -> list[str]:
        """Rooms whose evidence changed since their current plan, sorted by key.

        A room with at least one walk of an accepted recording is listed when it has no plan yet, or
        its current (newest) plan was made by another model version or other parameters, or a walk
        of the room is missing from that plan, or the plan used a walk that was erased since, or
        the room is marked for re-planning (a new georeference). One SQL query; rooms that did not
        change cost nothing downstream.
        """
        newer = aliased(FloorPlanRow)
        cur = (
            select(
                FloorPlanRow.id,
                FloorPlanRow.room_id,
                FloorPlanRow.model_version,
                FloorPlanRow.param_hash,
                FloorPlanRow.has_erased_inputs,
            )
            .where(
                ~exists().where(newer.room_id == FloorPlanRow.room_id, newer.version > FloorPlanRow.version)
            )
            .subquery("cur")
        )
        accepted_walk = (
            select(WalkRow.id)
            .join(RecordingRow, RecordingRow.id == WalkRow.recording_id)
            .where(WalkRow.room_id == RoomRow.id, RecordingRow.status == "accepted")
        )
        new_walk = accepted_walk.where(
            ~exists().where(PlanWalkRow.plan_id == cur.c.id, PlanWalkRow.walk_id == WalkRow.id)
        )
        erased = exists().where(PlanWalkRow.plan_id == cur.c.id, PlanWalkRow.walk_id.is_(None))
        q = (
            select(RoomRow.room_key)
            .outerjoin(cur, cur.c.room_id == RoomRow.id)
            .where(
                accepted_walk.exists(),
                or_(
                    cur.c.id.is_(None),
                    cur.c.model_version != model_version,
                    cur.c.param_hash != param_hash,
                    cur.c.has_erased_inputs,
                    RoomRow.needs_replan,
                    new_walk.exists(),
                    erased,
                ),
            )
            .order_by(RoomRow.room_key)
        )
        with self._read() as s:
            return list(s.scalars(q))

    def processed_recordings(self, sha256s: Sequence[str]) -> dict[str, RecordingStatus]:
        """Of the given content hashes, those whose recording is fully processed, with its status.

        Processed means quarantined, or accepted with at least one stored walk. A recording that was
        stored but whose walk was not (a run killed between the two) is not processed, so a re-run
        finishes it.
        """
        out: dict[str, RecordingStatus] = {}
        has_walk = exists().where(WalkRow.recording_id == RecordingRow.id)
        uniq = sorted(set(sha256s))
        with self._read() as s:
            for k in range(0, len(uniq), 500):
                chunk = uniq[k : k + 500]
                rows = s.execute(
                    select(RecordingRow.sha256, RecordingRow.status).where(
                        RecordingRow.sha256.in_(chunk),
                        or_(RecordingRow.status == "quarantined", has_walk),
                    )
                ).all()
                for sha, status in rows:
                    out[sha] = "quarantined" if status == "quarantined" else "accepted"
        return out

    def quarantined_recordings(self) -> list[RecordingInfo]:
        """Every quarantined recording with its error, oldest first."""
        with self._read() as s:
            rows = s.execute(
                select(RecordingRow, RoomRow.room_key)
                .join(RoomRow, RoomRow.id == RecordingRow.room_id)
                .where(RecordingRow.status == "quarantined")
                .order_by(RecordingRow.id)
            ).all()
            return [_recording_info(r, k) for r, k in rows]

    def counts(self) -> dict[str, int]:
        """Rows per kind: rooms, recordings (accepted, quarantined), walks, plan versions."""
        with self._read() as s:
            return {
                "rooms": int(s.scalar(select(func.count()).select_from(RoomRow)) or 0),
                "recordings": int(s.scalar(select(func.count()).select_from(RecordingRow)) or 0),
                "quarantined": int(
                    s.scalar(
                        select(func.count())
                        .select_from(RecordingRow)
                        .where(RecordingRow.status == "quarantined")
                    )
                    or 0
                ),
                "walks": int(s.scalar(select(func.count()).select_from(WalkRow)) or 0),
                "plan_versions": int(s.scalar(select(func.count()).select_from(FloorPlanRow)) or 0),
            }

    def rooms_needing_replan(self) -> list[str]:
        """Room keys marked for re-planning (after an erasure or a new georeference), sorted."""
        with self._read() as s:
            return list(
                s.scalars(select(RoomRow.room_key).where(RoomRow.needs_replan).order_by(RoomRow.room_key))
            )

    # ------------------------------------------------------------------ recordings
    def add_recording(
        self,
        room_key: str,
        data: bytes,
        *,
        format: str,
        contributor: str,
        status: RecordingStatus = "accepted",
        error: str | None = None,
    ) -> RecordingInfo:
        """Keep a raw upload: bytes in the blob store under their sha256, a row in ``recordings``.

        ``contributor`` is the raw device id or name; only its keyed hash is stored. Uploading the same
        bytes again returns the first recording (``created=False``) and stores nothing.
        """
        if status not in ("accepted", "quarantined"):
            raise InvalidInputError(f"status={status!r}; use 'accepted' or 'quarantined'")
        if status == "quarantined" and not error:
            raise InvalidInputError("a quarantined recording needs the error that put it there")
        pseudonym = self.pseudonymise(contributor)
        sha = self.blobs.put(data)
        for attempt in range(self.max_retries):
            try:
                with self._write() as s:
                    room = self._room(s, room_key)
                    rec = s.scalars(select(RecordingRow).where(RecordingRow.sha256 == sha)).one_or_none()
                    if rec is not None:
                        key = s.scalar(select(RoomRow.room_key).where(RoomRow.id == rec.room_id)) or room_key
                        return _recording_info(rec, key, created=False)
                    rec = RecordingRow(
                        sha256=sha,
                        room_id=room.id,
                        format=format,
                        size_bytes=len(data),
                        contributor_id=pseudonym,
                        status=status,
                        error=error,
                    )
                    s.add(rec)
                    s.flush()
                    return _recording_info(rec, room_key)
            except IntegrityError:
                if attempt == self.max_retries - 1:
                    raise
        raise StorageError("could not store the recording")  # pragma: no cover

    def ingest_recording(
        self,
        room_key: str,
        data: bytes,
        *,
        format: str,
        contributor: str,
        walk: Walk | None = None,
        error: str | None = None,
        trim_start_s: float | None = None,
        trim_end_s: float | None = None,
        odometry: dict[str, Any] | None = None,
    ) -> tuple[RecordingInfo, StoredWalk | None]:
        """Keep an upload and its walk together, in one transaction: both or neither.

        Give ``walk`` for a recording that was read, or ``error`` for one that could not be (it is
        kept quarantined with the error; its bytes are kept too). Bytes seen before return the first
        recording (``created=False``) and its walk; an accepted recording whose walk is missing (an
        interrupted older run) gets ``walk`` now.
        """
        if (walk is None) == (error is None):
            raise InvalidInputError("give either the walk of the recording or the error that stopped it")
        pseudonym = self.pseudonymise(contributor)
        sha = self.blobs.put(data)
        odo = _jsonable_extra(odometry or {})
        for attempt in range(self.max_retries):
            try:
                with self._write() as s:
                    room = self._room(s, room_key)
                    rec = s.scalars(select(RecordingRow).where(RecordingRow.sha256 == sha)).one_or_none()
                    created = rec is None
                    if rec is None:
                        rec = RecordingRow(
                            sha256=sha,
                            room_id=room.id,
                            format=format,
                            size_bytes=len(data),
                            contributor_id=pseudonym,
                            status="accepted" if walk is not None else "quarantined",
                            error=error,
                        )
                        s.add(rec)
                        s.flush()
                    key = s.scalar(select(RoomRow.room_key).where(RoomRow.id == rec.room_id)) or room_key
                    info = _recording_info(rec, key, created=created)
                    if rec.status != "accepted":
                        return info, None
                    row = s.scalars(
                        select(WalkRow).where(WalkRow.recording_id == rec.id).order_by(WalkRow.walk_index)
                    ).first()
                    if row is None and walk is not None:
                        row = _walk_row(rec, 0, walk, trim_start_s, trim_end_s, odo, RigidTransform())
                        s.add(row)
                        s.flush()
                    return info, None if row is None else self._stored_walk(row, key)
            except IntegrityError:
                if attempt == self.max_retries - 1:
                    raise
        raise StorageError("could not store the recording")  # pragma: no cover

    def quarantine_recording(self, recording_id: int, error: str) -> None:
        """Mark a recording quarantined with the error that put it there."""
        with self._write() as s:
            n = s.execute(
                update(RecordingRow)
                .where(RecordingRow.id == recording_id)
                .values(status="quarantined", error=error)
            ).rowcount  # type: ignore[attr-defined]
            if n != 1:
                raise InvalidInputError(f"no recording {recording_id}")

    def get_recording(self, recording_id: int) -> RecordingInfo:
        """The recording ``recording_id``."""
        with self._read() as s:
            row = s.execute(
                select(RecordingRow, RoomRow.room_key)
                .join(RoomRow, RoomRow.id == RecordingRow.room_id)
                .where(RecordingRow.id == recording_id)
            ).one_or_none()
            if row is None:
                raise InvalidInputError(f"no recording {recording_id}")
            return _recording_info(row[0], row[1])

    def recordings_of_room(self, room_key: str) -> list[RecordingInfo]:
        """The room's recordings, oldest first."""
        with self._read() as s:
            room = self._room(s, room_key)
            rows = s.scalars(
                select(RecordingRow).where(RecordingRow.room_id == room.id).order_by(RecordingRow.id)
            )
            return [_recording_info(r, room_key) for r in rows]

    def recording_bytes(self, recording_id: int) -> bytes:
        """The raw bytes of a recording, from the blob store."""
        return self.blobs.get(self.get_recording(recording_id).sha256)

    # ------------------------------------------------------------------ walks
    def add_walk(
        self,
        recording_id: int,
        walk: Walk,
        *,
        walk_index: int = 0,
        to_room: RigidTransform = RigidTransform(),
        trim_start_s: float | None = None,
        trim_end_s: float | None = None,
        odometry: dict[str, Any] | None = None,
    ) -> StoredWalk:
        """Store a processed walk of a recording (idempotent per ``(recording_id, walk_index)``).

        ``to_room`` maps the walk frame to the room frame (``pivot_to_m`` is the room-frame pivot).
        """
        odo = _jsonable_extra(odometry or {})
        for attempt in range(self.max_retries):
            try:
                with self._write() as s:
                    rec = s.get(RecordingRow, recording_id)
                    if rec is None:
                        raise InvalidInputError(f"no recording {recording_id}; add the recording first")
                    if rec.status != "accepted":
                        raise InvalidInputError(
                            f"recording {recording_id} is quarantined ({rec.error}); it gives no walks"
                        )
                    room_key = s.scalar(select(RoomRow.room_key).where(RoomRow.id == rec.room_id)) or ""
                    row = s.scalars(
                        select(WalkRow).where(
                            WalkRow.recording_id == recording_id, WalkRow.walk_index == walk_index
                        )
                    ).one_or_none()
                    if row is None:
                        row = _walk_row(rec, walk_index, walk, trim_start_s, trim_end_s, odo, to_room)
                        s.add(row)
                        s.flush()
                    return self._stored_walk(row, room_key)
            except IntegrityError:
                if attempt == self.max_retries - 1:
                    raise
        raise StorageError("could not store the walk")  # pragma: no cover

    @staticmethod
    def _stored_walk(row: WalkRow, room_key: str) -> StoredWalk:
        return StoredWalk(
            walk_id=row.id,
            recording_id=row.recording_id,
            room_key=room_key,
            walk_index=row.walk_index,
            walk=Walk(row.t_s, row.xy_m),
            to_room=RigidTransform(
                row.to_room_rotation_rad,
                (row.to_room_pivot_walk_x_m, row.to_room_pivot_walk_y_m),
                (row.to_room_pivot_room_x_m, row.to_room_pivot_room_y_m),
            ),
            trim_start_s=row.trim_start_s,
            trim_end_s=row.trim_end_s,
            odometry=dict(row.odometry or {}),
        )

    def walks_of_room(self, room_key: str) -> list[StoredWalk]:
        """The room's walks (of accepted recordings), in the order they were stored."""
        with self._read() as s:
            room = self._room(s, room_key)
            rows = s.scalars(
                select(WalkRow)
                .join(RecordingRow, RecordingRow.id == WalkRow.recording_id)
                .where(WalkRow.room_id == room.id, RecordingRow.status == "accepted")
                .order_by(WalkRow.id)
            )
            return [self._stored_walk(r, room_key) for r in rows]

    # ------------------------------------------------------------------ plans
    def save_plan(
        self,
        room_key: str,
        plan: Plan,
        *,
        walk_ids: Sequence[int],
        param_hash: str,
        walk_frames: Sequence[RigidTransform | None] | None = None,
    ) -> SavedPlan:
        """Store ``plan`` as the room's next version, unless the current version has the same inputs.

        Parameters
        ----------
        room_key : the room.
        plan : the core's plan, in the frame of the walk ``walk_ids[0]``.
        walk_ids : the stored walks that went in (first: the plan's frame); ``len == plan.n_walks``.
        param_hash : :func:`hash_params` of the run parameters.
        walk_frames : optionally, each walk's frame to the first walk's frame as the plan registered
            them (:func:`w2m_core.grid.walks_in_first_frame`); the walks' ``to_room`` transforms are
            updated from them in the same transaction, so a stored walk can be drawn in its room. A
            ``None`` leaves that walk's ``to_room`` as it was (a walk the plan did not fuse, whose
            pose is only a guess). In a georeferenced room, a first walk that carries an anchor (a
            lon/lat trajectory, ``odometry["anchor_lon_deg"]`` / ``["anchor_lat_deg"]``) is placed in
            the room frame by it (:meth:`storage.geo.Georeference.frame_of`), and its ``to_room``
            updated.

        Returns
        -------
        SavedPlan
            ``created=False`` (and the current version) when nothing changed.

        Raises
        ------
        InvalidInputError
            Unknown room, walks not of this room, or ``walk_ids`` not matching ``plan.n_walks``.
        StorageError
            The database failed, or the write lost its race ``max_retries`` times.
        """
        ids = [int(w) for w in walk_ids]
        if not ids or len(set(ids)) != len(ids):
            raise InvalidInputError(f"walk_ids={ids}; give the distinct ids of the walks that went in")
        if len(ids) != plan.n_walks:
            raise InvalidInputError(
                f"the plan says it used {plan.n_walks} walks but {len(ids)} walk ids were given"
            )
        h = _inputs_hash(ids, plan.model_version, param_hash)
        with self._read() as s:
            room = self._room(s, room_key)
            georef = _georef(room)
            found = {
                r.id: r
                for r in s.execute(
                    select(
                        WalkRow.id,
                        WalkRow.room_id,
                        WalkRow.to_room_rotation_rad,
                        WalkRow.to_room_pivot_walk_x_m,
                        WalkRow.to_room_pivot_walk_y_m,
                        WalkRow.to_room_pivot_room_x_m,
                        WalkRow.to_room_pivot_room_y_m,
                        WalkRow.odometry,
                    ).where(WalkRow.id.in_(ids))
                ).all()
            }
            missing = [w for w in ids if w not in found or found[w].room_id != room.id]
            if missing:
                raise InvalidInputError(f"walks {missing} are not stored walks of room {room_key!r}")
            first = found[ids[0]]
            to_room = RigidTransform(
                first.to_room_rotation_rad,
                (first.to_room_pivot_walk_x_m, first.to_room_pivot_walk_y_m),
                (first.to_room_pivot_room_x_m, first.to_room_pivot_room_y_m),
            )
            anchor = walk_anchor(first.odometry)
            placed: dict[int, RigidTransform] = {}
            if georef is not None and anchor is not None:  # a lon/lat walk in a georeferenced room
                to_room = georef.frame_of(anchor)
                placed[ids[0]] = to_room
        prepared = self._prepare(plan, to_room, georef)
        if placed:
            prepared["walk_to_room"] = placed
        if walk_frames is not None:
            if len(walk_frames) != len(ids):
                raise InvalidInputError(f"{len(walk_frames)} walk frames for {len(ids)} walks")
            prepared.setdefault("walk_to_room", {}).update(
                {
                    w: to_room.compose(f)
                    for w, f in zip(ids[1:], walk_frames[1:], strict=True)
                    if f is not None
                }
            )
        delay = 0.01
        for attempt in range(self.max_retries):
            try:
                return self._write_plan(room_key, plan, ids, param_hash, h, prepared)
            except IntegrityError as exc:
                if not _is_version_clash(exc):
                    raise StorageError(f"cannot store the plan of room {room_key!r}: {exc.orig}") from exc
                log.debug("plan write of %s lost a race (attempt %d); retrying", room_key, attempt + 1)
            except OperationalError as exc:
                if not _is_transient(exc):
                    raise StorageError(f"the database failed: {exc.orig}") from exc
                log.debug("plan write of %s hit %s (attempt %d); retrying", room_key, exc.orig, attempt + 1)
            time.sleep(delay * (1 + random.random()))
            delay = min(delay * 2, 1.0)
        raise StorageError(
            f"could not store the plan of room {room_key!r} after {self.max_retries} attempts "
            "(other writers kept winning); try again"
        )

    @staticmethod
    def _prepare(plan: Plan, to_room: RigidTransform, georef: Georeference | None) -> dict[str, Any]:
        """Everything of a plan's rows that needs no database (outside the transaction)."""
        if to_room.is_identity:
            footprint: BaseGeometry = plan.footprint
            doors: list[BaseGeometry] = list(plan.doors)
            furniture: list[BaseGeometry] = list(plan.furniture.geoms)
            room_to_grid = plan.transform
        else:
            m = to_room.shapely_coefficients()
            footprint = affinity.affine_transform(plan.footprint, m)
            doors = [affinity.affine_transform(d, m) for d in plan.doors]
            furniture = [affinity.affine_transform(p, m) for p in plan.furniture.geoms]
            room_to_grid = plan.transform.compose(to_room.inverse())
        fp = _geo(footprint, georef)
        bbox = fp.wgs84.bounds if fp.wgs84 is not None else (None, None, None, None)
        centroid = fp.wgs84.centroid if fp.wgs84 is not None else None
        return {
            "footprint": fp,
            "doors": [_geo(d, georef) for d in doors],
            "furniture": [_geo(p, georef) for p in furniture],
            "bbox": bbox,
            "centroid": None if centroid is None else (centroid.x, centroid.y),
            "room_to_grid": room_to_grid,
            "area_m2": float(footprint.area),
            "furniture_area_m2": float(sum(p.area for p in furniture)),
            "mean_confidence": mean_confidence(plan),
            "extra": _jsonable_extra(plan.extra),
        }

    def _write_plan(
        self, room_key: str, plan: Plan, ids: list[int], param_hash: str, h: str, p: dict[str, Any]
    ) -> SavedPlan:
        with self._write() as s:
            room = self._room(s, room_key, lock=self._postgres)
            latest = s.scalars(
                select(FloorPlanRow)
                .where(FloorPlanRow.room_id == room.id)
                .order_by(FloorPlanRow.version.desc())
                .limit(1)
            ).one_or_none()
            self._set_walk_frames(s, p.get("walk_to_room", {}))
            if latest is not None and latest.inputs_hash == h:
                if room.needs_replan and not latest.has_erased_inputs:
                    room.needs_replan = False
                return SavedPlan(room_key, latest.id, latest.version, created=False)
            version = (latest.version if latest is not None else 0) + 1
            fp: _Geo = p["footprint"]
            bbox = p["bbox"]
            centroid = p["centroid"] or (None, None)
            row = FloorPlanRow(
                room_id=room.id,
                version=version,
                model_version=plan.model_version,
                param_hash=param_hash,
                inputs_hash=h,
                n_walks=len(ids),
                has_erased_inputs=False,
                footprint=fp.local,
                footprint_wgs84=fp.wgs84,
                footprint_wkt=fp.wkt,
                footprint_geojson=fp.geojson,
                footprint_lonlat_geojson=fp.lonlat_geojson,
                min_lon_deg=bbox[0],
                min_lat_deg=bbox[1],
                max_lon_deg=bbox[2],
                max_lat_deg=bbox[3],
                centroid_lon_deg=centroid[0],
                centroid_lat_deg=centroid[1],
                area_m2=p["area_m2"],
                n_doors=len(plan.doors),
                furniture_area_m2=p["furniture_area_m2"],
                mean_confidence=p["mean_confidence"],
                footprint_confidence=float(plan.footprint_confidence),
                extra=p["extra"],
            )
            s.add(row)
            s.flush()
            doors = [
                {
                    "plan_id": row.id,
                    "door_index": k,
                    "geom": g.local,
                    "geom_wgs84": g.wgs84,
                    "wkt": g.wkt,
                    "geojson": g.geojson,
                    "lonlat_geojson": g.lonlat_geojson,
                    "width_m": float(g.local.length),
                    "confidence": float(c),
                }
                for k, (g, c) in enumerate(zip(p["doors"], plan.door_confidences, strict=True))
            ]
            furniture = [
                {
                    "plan_id": row.id,
                    "furniture_index": k,
                    "geom": g.local,
                    "geom_wgs84": g.wgs84,
                    "wkt": g.wkt,
                    "geojson": g.geojson,
                    "lonlat_geojson": g.lonlat_geojson,
                    "area_m2": float(g.local.area),
                    "confidence": float(c),
                }
                for k, (g, c) in enumerate(zip(p["furniture"], plan.furniture_confidences, strict=True))
            ]
            if doors:
                s.execute(insert(PlanDoorRow), doors)
            if furniture:
                s.execute(insert(PlanFurnitureRow), furniture)
            s.execute(
                insert(PlanWalkRow),
                [{"plan_id": row.id, "position": k, "walk_id": w} for k, w in enumerate(ids)],
            )
            grid = _grid_row(plan, p["room_to_grid"])
            grid.plan_id = row.id
            s.add(grid)
            room.needs_replan = False
            s.flush()
            return SavedPlan(room_key, row.id, version, created=True)

    @staticmethod
    def _set_walk_frames(s: Session, frames: dict[int, RigidTransform]) -> None:
        for walk_id, t in frames.items():
            s.execute(update(WalkRow).where(WalkRow.id == walk_id).values(**_to_room_columns(t)))

    def _load_plan(self, s: Session, row: FloorPlanRow, room_key: str) -> StoredPlan:
        doors = list(
            s.scalars(
                select(PlanDoorRow).where(PlanDoorRow.plan_id == row.id).order_by(PlanDoorRow.door_index)
            )
        )
        furn = list(
            s.scalars(
                select(PlanFurnitureRow)
                .where(PlanFurnitureRow.plan_id == row.id)
                .order_by(PlanFurnitureRow.furniture_index)
            )
        )
        g = s.get(ConfidenceGridRow, row.id)
        if g is None:
            raise StorageError(f"plan {row.id} of room {room_key!r} has no grid row; the database is damaged")
        walk_ids = tuple(
            s.scalars(
                select(PlanWalkRow.walk_id)
                .where(PlanWalkRow.plan_id == row.id)
                .order_by(PlanWalkRow.position)
            )
        )
        confidence = None
        if g.interior_prob is not None:
            assert g.furniture_prob is not None and g.door_prob_h is not None and g.door_prob_v is not None
            confidence = CellConfidence(g.interior_prob, g.furniture_prob, g.door_prob_h, g.door_prob_v)
        footprint = row.footprint
        if not isinstance(footprint, Polygon):
            raise StorageError(
                f"plan {row.id}: the stored footprint is a {footprint.geom_type}, not a Polygon"
            )
        door_geoms: list[LineString] = []
        for d in doors:
            if not isinstance(d.geom, LineString):
                raise StorageError(f"plan {row.id}: door {d.door_index} is not a LineString")
            door_geoms.append(d.geom)
        furn_polys = [f.geom for f in furn if isinstance(f.geom, Polygon)]
        plan = Plan(
            footprint=footprint,
            doors=tuple(door_geoms),
            furniture=MultiPolygon(furn_polys),
            footprint_confidence=row.footprint_confidence,
            door_confidences=tuple(d.confidence for d in doors),
            furniture_confidences=tuple(f.confidence for f in furn),
            grid=FloorPlanGrid(g.cells, g.seg_h, g.seg_v, g.cell_size_m),
            transform=RigidTransform(
                g.rotation_rad, (g.pivot_room_x_m, g.pivot_room_y_m), (g.pivot_grid_x_m, g.pivot_grid_y_m)
            ),
            model_version=row.model_version,
            n_walks=row.n_walks,
            confidence=confidence,
            extra=dict(row.extra or {}),
        )
        return StoredPlan(_summary(row, room_key), plan, walk_ids)

    def current_plan(self, room_key: str) -> StoredPlan | None:
        """The room's newest plan version, or ``None`` before its first plan."""
        with self._read() as s:
            room = self._room(s, room_key)
            row = s.scalars(
                select(FloorPlanRow)
                .where(FloorPlanRow.room_id == room.id)
                .order_by(FloorPlanRow.version.desc())
                .limit(1)
            ).one_or_none()
            return None if row is None else self._load_plan(s, row, room_key)

    def plan_version(self, room_key: str, version: int) -> StoredPlan:
        """Version ``version`` of the room's plan.

        Raises
        ------
        InvalidInputError
            There is no such version.
        """
        with self._read() as s:
            room = self._room(s, room_key)
            row = s.scalars(
                select(FloorPlanRow).where(FloorPlanRow.room_id == room.id, FloorPlanRow.version == version)
            ).one_or_none()
            if row is None:
                raise InvalidInputError(f"room {room_key!r} has no plan version {version}")
            return self._load_plan(s, row, room_key)

    def plan_history(self, room_key: str) -> list[PlanSummary]:
        """Every version of the room's plan, oldest first."""
        with self._read() as s:
            room = self._room(s, room_key)
            rows = s.scalars(
                select(FloorPlanRow).where(FloorPlanRow.room_id == room.id).order_by(FloorPlanRow.version)
            )
            return [_summary(r, room_key) for r in rows]

    @staticmethod
    def _current() -> Select[FloorPlanRow, str]:
        newer = aliased(FloorPlanRow)
        return (
            select(FloorPlanRow, RoomRow.room_key)
            .join(RoomRow, RoomRow.id == FloorPlanRow.room_id)
            .where(
                ~exists().where(newer.room_id == FloorPlanRow.room_id, newer.version > FloorPlanRow.version)
            )
        )

    def current_plans_in_bbox(
        self, min_lon_deg: float, min_lat_deg: float, max_lon_deg: float, max_lat_deg: float
    ) -> list[PlanSummary]:
        """Current plans of georeferenced rooms whose footprint's bounding box meets a WGS84 box.

        PostGIS uses the GiST index and ``&&``; SQLite the bounding-box columns. Sorted by room key.
        """
        if not (min_lon_deg <= max_lon_deg and min_lat_deg <= max_lat_deg):
            raise InvalidInputError("the box needs min_lon <= max_lon and min_lat <= max_lat")
        q = self._current()
        if self._postgres:
            env = func.ST_MakeEnvelope(min_lon_deg, min_lat_deg, max_lon_deg, max_lat_deg, 4326)
            q = q.where(FloorPlanRow.footprint_wgs84.op("&&")(env))
        else:
            # Rooms are far smaller than _MAX_ROOM_EXTENT_DEG, so this bound lets the
            # (min_lon_deg, min_lat_deg) index scan a narrow range instead of half the table.
            q = q.where(
                FloorPlanRow.min_lon_deg >= min_lon_deg - _MAX_ROOM_EXTENT_DEG,
                FloorPlanRow.min_lon_deg <= max_lon_deg,
                FloorPlanRow.max_lon_deg >= min_lon_deg,
                FloorPlanRow.min_lat_deg <= max_lat_deg,
                FloorPlanRow.max_lat_deg >= min_lat_deg,
            )
        q = q.order_by(RoomRow.room_key)
        with self._read() as s:
            return [_summary(r, k) for r, k in s.execute(q).all()]

    def current_plans(self) -> list[PlanSummary]:
        """The current version of every room's plan, by room key."""
        with self._read() as s:
            return [_summary(r, k) for r, k in s.execute(self._current().order_by(RoomRow.room_key)).all()]

    # ------------------------------------------------------------------ erasure
    def forget_contributor(self, contributor: str, *, pseudonymous: bool = False) -> ForgetReport:
        """Erase a contributor: their recordings (rows and blobs) and walks.

        The rooms they walked are marked for re-planning; plan versions built from their walks are
        flagged ``has_erased_inputs`` and lose the link to the erased walks, and the next plan of the
        room (built from the remaining walks) supersedes them.

        Parameters
        ----------
        contributor : the raw device id or name, or with ``pseudonymous=True`` the contributor id.
        """
        pid = contributor if pseudonymous else self.pseudonymise(contributor)
        with self._write() as s:
            recs = s.execute(
                select(RecordingRow.id, RecordingRow.sha256).where(RecordingRow.contributor_id == pid)
            ).all()
            rec_ids = [r[0] for r in recs]
            shas = [r[1] for r in recs]
            walk_ids = list(s.scalars(select(WalkRow.id).where(WalkRow.recording_id.in_(rec_ids))).all())
            plan_ids = sorted(
                set(s.scalars(select(PlanWalkRow.plan_id).where(PlanWalkRow.walk_id.in_(walk_ids))).all())
            )
            if plan_ids:
                s.execute(
                    update(FloorPlanRow).where(FloorPlanRow.id.in_(plan_ids)).values(has_erased_inputs=True)
                )
            replan_rooms = sorted(
                set(s.scalars(select(FloorPlanRow.room_id).where(FloorPlanRow.id.in_(plan_ids))).all())
            )
            if replan_rooms:
                s.execute(update(RoomRow).where(RoomRow.id.in_(replan_rooms)).values(needs_replan=True))
            s.execute(update(PlanWalkRow).where(PlanWalkRow.walk_id.in_(walk_ids)).values(walk_id=None))
            s.execute(delete(WalkRow).where(WalkRow.id.in_(walk_ids)))
            s.execute(delete(RecordingRow).where(RecordingRow.id.in_(rec_ids)))
            keys = tuple(
                s.scalars(
                    select(RoomRow.room_key).where(RoomRow.id.in_(replan_rooms)).order_by(RoomRow.room_key)
                )
            )
        n_blobs = sum(self.blobs.delete(sha) for sha in shas)
        log.info(
            "erased contributor: %d recordings, %d walks, %d rooms to re-plan",
            len(rec_ids),
            len(walk_ids),
            len(keys),
        )
        return ForgetReport(pid, len(rec_ids), len(walk_ids), n_blobs, keys, tuple(plan_ids))
