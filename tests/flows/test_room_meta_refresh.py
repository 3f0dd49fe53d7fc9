"""A changed ``room.json`` is applied on the next run for its room, even when no new recording comes with it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from sqlalchemy import text

from flows.nightly import nightly
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox

pytestmark = pytest.mark.usefixtures("prefect_api")


def test_a_fixed_room_json_is_applied_and_the_room_replanned_in_wgs84(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 1})
    (inbox / "room-a" / "room.json").write_text('{"site": "Campus", "anchor_lon_deg": "eight"}')  # a typo
    first = nightly(str(inbox))
    assert first.ingest.n_ingested == 2 and "room-a" in first.ingest.warnings
    with Repository.open(StorageSettings(data_dir=w2m_env)) as repo:
        room = repo.get_room("room-a")
        assert room.site is None and not room.is_georeferenced

    fixed = {"site": "Campus", "building": "HQ", "anchor_lon_deg": 8.5417, "anchor_lat_deg": 47.3769}
    (inbox / "room-a" / "room.json").write_text(json.dumps(fixed))
    second = nightly(str(inbox))  # no new file at all
    assert second.ingest.n_ingested == 0 and second.ingest.n_skipped == 2
    assert second.ingest.rooms_updated == ("room-a",) and second.ingest.warnings == {}
    assert second.reconstruct.versions == {"room-a": 2}  # re-planned: its plan now has WGS84 geometry
    with Repository.open(StorageSettings(data_dir=w2m_env)) as repo:
        room = repo.get_room("room-a")
        assert (room.site, room.building, room.anchor_lon_deg) == ("Campus", "HQ", 8.5417)
        (row,) = [p for p in repo.current_plans() if p.room_key == "room-a"]
        assert row.version == 2
        with repo.engine.connect() as c:
            lon = c.execute(
                text("SELECT centroid_lon_deg FROM current_floor_plans WHERE room_key = 'room-a'")
            )
            assert abs(lon.scalar_one() - 8.5417) < 0.001  # the WGS84 geometry follows the anchor

    third = nightly(str(inbox))  # nothing changed: nothing updated, nothing re-planned
    assert third.ingest.rooms_updated == () and third.reconstruct.versions == {}
