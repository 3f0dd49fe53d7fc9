"""Sites, buildings and the rooms in them, on SQLite and PostgreSQL."""

from __future__ import annotations

from storage.records import BuildingInfo
from storage.repository import Repository
from w2m_core.geo import Georeference


def _fill(repo: Repository) -> None:
    geo = Georeference(8.54, 47.37, 10.0)
    repo.ensure_room("hq-101", geo, site="Campus", building="HQ")
    repo.ensure_room("hq-102", site="Campus", building="HQ")
    repo.ensure_room("lab_1", geo, site="Campus", building="Lab 50%")
    repo.ensure_room("mall-shop-7", site="Mall", building="East")
    repo.ensure_room("loose-room")


def test_buildings_count_their_rooms_and_the_georeferenced_ones(repo: Repository) -> None:
    _fill(repo)
    assert repo.buildings() == [
        BuildingInfo("Campus", "HQ", 2, 1),
        BuildingInfo("Campus", "Lab 50%", 1, 1),
        BuildingInfo("Mall", "East", 1, 0),
    ]


def test_rooms_by_building_site_or_search(repo: Repository) -> None:
    _fill(repo)
    keys = lambda rooms: [r.room_key for r in rooms]  # noqa: E731
    assert keys(repo.rooms()) == ["hq-101", "hq-102", "lab_1", "loose-room", "mall-shop-7"]
    hq = repo.rooms(site="Campus", building="HQ")
    assert keys(hq) == ["hq-101", "hq-102"] and {(r.site, r.building) for r in hq} == {("Campus", "HQ")}
    assert hq[0].is_georeferenced and not hq[1].is_georeferenced
    assert keys(repo.rooms(site="Campus")) == ["hq-101", "hq-102", "lab_1"]
    assert keys(repo.rooms(building="")) == ["loose-room"]
    assert keys(repo.rooms(search="MALL")) == ["mall-shop-7"]  # the site's name matches, any case
    assert keys(repo.rooms(search="50%")) == ["lab_1"]  # a substring, not a LIKE pattern
    assert keys(repo.rooms(search="_")) == ["lab_1"]
    assert repo.rooms(search="nothing like it") == []


def test_a_room_comes_with_its_building(repo: Repository) -> None:
    _fill(repo)
    room = repo.room("hq-101")
    assert room is not None and (room.site, room.building, room.heading_deg) == ("Campus", "HQ", 10.0)
    assert repo.get_room("mall-shop-7").building == "East"
    assert repo.get_room("loose-room").building is None
    assert repo.room("no-such-room") is None
