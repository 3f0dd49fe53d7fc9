"""The catalogue of the plan database: sites and buildings, and the rooms in them (for viewers and exports)."""

from __future__ import annotations

from sqlalchemy import Select, func, or_, select

from storage.records import BuildingInfo, RoomInfo
from storage.repository._rows import room_info
from storage.repository._session import Sessions
from storage.schema import Building, RoomRow, Site

__all__ = ["Catalogue", "rooms_with_buildings"]


def rooms_with_buildings() -> Select[RoomRow, str, str]:
    """Rooms with the names of their site and building (NULL for a room in no building)."""
    return (
        select(RoomRow, Site.name, Building.name)
        .outerjoin(Building, Building.id == RoomRow.building_id)
        .outerjoin(Site, Site.id == Building.site_id)
    )


class Catalogue(Sessions):
    """Sites, buildings and rooms, read-only."""

    def buildings(self) -> list[BuildingInfo]:
        """Every building with its room counts, by site and name; one query."""
        georef = func.count(RoomRow.anchor_lon_deg)  # counts the rows whose anchor is not NULL
        q = (
            select(Site.name, Building.name, func.count(RoomRow.id), georef)
            .join(Building, Building.site_id == Site.id)
            .outerjoin(RoomRow, RoomRow.building_id == Building.id)
            .group_by(Site.name, Building.name)
            .order_by(Site.name, Building.name)
        )
        with self._read() as s:
            return [BuildingInfo(site, name, int(n), int(g)) for site, name, n, g in s.execute(q).all()]

    def rooms(
        self, site: str | None = None, building: str | None = None, search: str | None = None
    ) -> list[RoomInfo]:
        """The rooms, by key, with their site and building (all, or those that match).

        ``site`` / ``building`` keep the rooms of one site or building; ``search`` those whose key,
        site or building contains it (case-insensitive, a plain substring). ``building`` names a building of ``site``; ``building=""`` and ``site=""`` select the rooms in
        no building.
        """
        q = rooms_with_buildings()
        if site == "" or building == "":
            q = q.where(RoomRow.building_id.is_(None))
        else:
            if site is not None:
                q = q.where(Site.name == site)
            if building is not None:
                q = q.where(Building.name == building)
        if search:  # a substring, not a pattern: % and _ match themselves
            text = search.lower()
            q = q.where(
                or_(
                    *(
                        func.lower(col).contains(text, autoescape=True)
                        for col in (RoomRow.room_key, Site.name, Building.name)
                    )
                )
            )
        with self._read() as s:
            rows = s.execute(q.order_by(RoomRow.room_key)).all()
            return [room_info(room, site_name, building_name) for room, site_name, building_name in rows]

    def room(self, room_key: str) -> RoomInfo | None:
        """The room ``room_key`` with its site and building, or ``None``."""
        with self._read() as s:
            row = s.execute(rooms_with_buildings().where(RoomRow.room_key == room_key)).one_or_none()
            return None if row is None else room_info(row[0], row[1], row[2])
