"""Loading floor-plan versions (in the room frame) and querying rooms' current plans."""

from __future__ import annotations

from sqlalchemy import Select, exists, func, select
from sqlalchemy.orm import Session, aliased

from storage.records import PlanSummary, StoredPlan
from storage.repository._rooms import find_room, rows_of_room
from storage.repository._rows import plan_summary, stored_plan
from storage.repository._session import Sessions
from storage.schema import (
    ConfidenceGridRow,
    FloorPlanRow,
    PlanDoorRow,
    PlanFurnitureRow,
    PlanWalkRow,
    RoomRow,
)
from w2m_core.errors import InvalidInputError, StorageError

__all__ = ["PlanReader", "latest_plan_row"]

_MAX_ROOM_EXTENT_DEG = 0.05
"""Upper bound on a room's longitude extent (about 3.8 km at the equator) for SQLite box queries."""


def latest_plan_row(s: Session, room_id: int) -> FloorPlanRow | None:
    """The row of the room's current (newest) plan version, or ``None`` before its first plan."""
    return s.scalars(
        select(FloorPlanRow)
        .where(FloorPlanRow.room_id == room_id)
        .order_by(FloorPlanRow.version.desc())
        .limit(1)
    ).one_or_none()


def _load_plan(s: Session, row: FloorPlanRow, room_key: str) -> StoredPlan:
    """The plan version of ``row`` with its doors, furniture, grid, walk ids and their registration."""
    doors = list(
        s.scalars(select(PlanDoorRow).where(PlanDoorRow.plan_id == row.id).order_by(PlanDoorRow.door_index))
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
    walks = list(
        s.scalars(select(PlanWalkRow).where(PlanWalkRow.plan_id == row.id).order_by(PlanWalkRow.position))
    )
    return stored_plan(row, room_key, doors, furn, g, walks)


def _current() -> Select[FloorPlanRow, str]:
    """The current (newest) version of every room's plan, with its room key."""
    newer = aliased(FloorPlanRow)
    return (
        select(FloorPlanRow, RoomRow.room_key)
        .join(RoomRow, RoomRow.id == FloorPlanRow.room_id)
        .where(~exists().where(newer.room_id == FloorPlanRow.room_id, newer.version > FloorPlanRow.version))
    )


class PlanReader(Sessions):
    """Plan versions out: the current one, one by number, a room's history, current plans in a box."""

    def current_plan(self, room_key: str) -> StoredPlan | None:
        """The room's newest plan version, or ``None`` before its first plan."""
        with self._read() as s:
            row = latest_plan_row(s, find_room(s, room_key).id)
            return None if row is None else _load_plan(s, row, room_key)

    def plan_version(self, room_key: str, version: int) -> StoredPlan:
        """Version ``version`` of the room's plan.

        Raises
        ------
        InvalidInputError
            There is no such version.
        """
        with self._read() as s:
            room = find_room(s, room_key)
            row = s.scalars(
                select(FloorPlanRow).where(FloorPlanRow.room_id == room.id, FloorPlanRow.version == version)
            ).one_or_none()
            if row is None:
                raise InvalidInputError(f"room {room_key!r} has no plan version {version}")
            return _load_plan(s, row, room_key)

    def plan_history(self, room_key: str) -> list[PlanSummary]:
        """Every version of the room's plan, oldest first."""
        with self._read() as s:
            rows = rows_of_room(s, room_key, FloorPlanRow, FloorPlanRow.version)
            return [plan_summary(r, room_key) for r in rows]

    def current_plans_in_bbox(
        self, min_lon_deg: float, min_lat_deg: float, max_lon_deg: float, max_lat_deg: float
    ) -> list[PlanSummary]:
        """Current plans of georeferenced rooms whose footprint's bounding box meets a WGS84 box.

        PostGIS uses the GiST index and ``&&``; SQLite the bounding-box columns. Sorted by room key.
        """
        if not (min_lon_deg <= max_lon_deg and min_lat_deg <= max_lat_deg):
            raise InvalidInputError("the box needs min_lon <= max_lon and min_lat <= max_lat")
        q = _current()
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
            return [plan_summary(r, k) for r, k in s.execute(q).all()]

    def current_plans(self) -> list[PlanSummary]:
        """The current version of every room's plan, by room key."""
        with self._read() as s:
            return [plan_summary(r, k) for r, k in s.execute(_current().order_by(RoomRow.room_key)).all()]

    def fused_walk_counts(self, plan_ids: list[int]) -> dict[int, int]:
        """How many of each plan's walks were fused (gave it evidence), by plan id; one query.

        A plan of one walk counts it; a walk erased since still counts for the version it made.
        """
        if not plan_ids:
            return {}
        with self._read() as s:
            q = (
                select(PlanWalkRow.plan_id, func.count())
                .where(PlanWalkRow.plan_id.in_(plan_ids), PlanWalkRow.fused)
                .group_by(PlanWalkRow.plan_id)
            )
            counts = {int(p): int(n) for p, n in s.execute(q).all()}
        return {p: counts.get(p, 0) for p in plan_ids}
