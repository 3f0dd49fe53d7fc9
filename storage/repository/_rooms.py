"""Rooms (with their site and building), which of them need a new plan, and the database's counts."""

from __future__ import annotations

from typing import TypeVar

from sqlalchemy import exists, func, or_, select
from sqlalchemy.exc import DBAPIError, IntegrityError
from sqlalchemy.orm import InstrumentedAttribute, Session, aliased

from storage.records import RoomInfo
from storage.repository._catalogue import rooms_with_buildings
from storage.repository._rows import room_info
from storage.repository._session import Sessions, database_error, is_transient
from storage.schema import Building, FloorPlanRow, PlanWalkRow, RecordingRow, RoomRow, Site, WalkRow
from w2m_core.errors import InvalidInputError
from w2m_core.geo import Georeference

__all__ = ["Rooms", "find_room", "rows_of_room"]


def find_room(s: Session, room_key: str, *, lock: bool = False) -> RoomRow:
    """The row of the room ``room_key``, locked ``FOR UPDATE`` with ``lock``.

    Raises
    ------
    InvalidInputError
        There is no such room.
    """
    q = select(RoomRow).where(RoomRow.room_key == room_key)
    if lock:
        q = q.with_for_update()
    room = s.scalars(q).one_or_none()
    if room is None:
        raise InvalidInputError(
            f"no room {room_key!r} in the database; rooms come in with their recordings (w2m ingest INBOX), and w2m plans list shows the stored ones"
        )
    return room


_R = TypeVar("_R", FloorPlanRow, RecordingRow)


def rows_of_room(
    s: Session, room_key: str, table: type[_R], order_by: InstrumentedAttribute[int]
) -> list[_R]:
    """The rows of ``table`` (plan versions or recordings) of the room ``room_key``, by ``order_by``.

    Raises
    ------
    InvalidInputError
        There is no such room.
    """
    room = find_room(s, room_key)
    return list(s.scalars(select(table).where(table.room_id == room.id).order_by(order_by)))


def _building_id(s: Session, site: str, building: str) -> int:
    """The id of the building ``building`` of the site ``site``, both created when new."""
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


def _retry_room_race(exc: DBAPIError, attempt: int, last: bool) -> bool:
    """Retry a room written by another writer at the same time, and transient failures, until the last."""
    if isinstance(exc, IntegrityError):
        return not last
    if not is_transient(exc) or last:
        raise database_error(exc) from exc
    return True


class Rooms(Sessions):
    """Rooms: created, georeferenced, placed in a building; and which need re-planning."""

    def ensure_room(
        self,
        room_key: str,
        georef: Georeference | None = None,
        *,
        site: str | None = None,
        building: str | None = None,
    ) -> RoomInfo:
        """The room ``room_key``, created when new; ``georef``/``building`` update it when given.

        A new georeference of a room that had another marks it for re-planning (its stored WGS84
        geometry is stale).

        Raises
        ------
        InvalidInputError
            A key that is empty or over 200 characters, or a building without its site.
        """
        if not room_key or len(room_key) > 200:
            raise InvalidInputError(f"room key {room_key!r} must be 1 to 200 characters")
        if building is not None and site is None:
            raise InvalidInputError("a building needs its site; pass site= as well")

        def write(s: Session) -> RoomInfo:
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
                room.building_id = _building_id(s, site, building)
            s.flush()
            return room_info(room, site, building)

        return self._run_in_transaction(
            write, retry_if=_retry_room_race, gave_up=f"could not create room {room_key!r}"
        )

    def get_room(self, room_key: str) -> RoomInfo:
        """The room ``room_key``.

        Raises
        ------
        InvalidInputError
            There is no such room.
        """
        with self._read() as s:
            row = s.execute(rooms_with_buildings().where(RoomRow.room_key == room_key)).one_or_none()
            if row is None:
                find_room(s, room_key)  # raises the error that names the room
            assert row is not None
            return room_info(row[0], row[1], row[2])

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

    def rooms_needing_replan(self) -> list[str]:
        """Room keys marked for re-planning (after an erasure or a new georeference), sorted."""
        with self._read() as s:
            return list(
                s.scalars(select(RoomRow.room_key).where(RoomRow.needs_replan).order_by(RoomRow.room_key))
            )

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
