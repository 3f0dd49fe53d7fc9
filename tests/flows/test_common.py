"""The process's shared repositories: one per database, and closed on request."""

from __future__ import annotations

from pathlib import Path

from flows.common import forget_repositories, repository, settings_for


def test_a_database_gets_one_repository_until_it_is_forgotten(tmp_path: Path) -> None:
    settings = settings_for(f"sqlite:///{tmp_path / 'w2m.db'}", str(tmp_path / "blobs"))
    first = repository(settings)
    assert repository(settings) is first
    first.ensure_room("r1")
    assert [r.room_key for r in first.rooms()] == ["r1"]
    assert first.engine.pool.checkedin() >= 1  # an idle connection to the file is kept
    forget_repositories()
    assert first.engine.pool.checkedin() == 0  # closed
    (tmp_path / "w2m.db").unlink()  # the database replaced under the running process
    second = repository(settings)
    assert second is not first
    assert second.rooms() == []  # a fresh engine, migrated on the new, empty file
