"""A walk that cannot be planned never keeps its room from a plan: quarantined at ingest or left out by reconstruct."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flows.nightly import nightly
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import room_walks
from w2m_core.recordings import write_walk_csv
from w2m_core.types import Walk

pytestmark = pytest.mark.usefixtures("prefect_api")


def _spiked(walk: Walk, x_m: float) -> Walk:
    xy = walk.xy_m.copy()
    xy[len(xy) // 2, 0] = x_m
    return Walk(walk.t_s, xy)


def _corridor(length_m: float) -> Walk:
    """A walk down a corridor of ``length_m`` and back at 1.2 m/s: wider than the grid, within ReadLimits."""
    x = np.r_[np.arange(0.0, length_m, 0.12), np.arange(length_m, 0.0, -0.12)]
    return Walk(np.arange(x.size) * 0.1, np.c_[x, 1.0 + 0.2 * np.sin(x)])


def test_a_walk_wider_than_the_grid_is_left_out_and_its_room_planned(
    tmp_path: Path, run_settings: StorageSettings
) -> None:
    inbox = tmp_path / "inbox"
    (inbox / "room-a").mkdir(parents=True)
    (inbox / "room-b").mkdir()
    write_walk_csv(room_walks(0)[0], inbox / "room-a" / "walk-1.csv")
    write_walk_csv(_corridor(30.0), inbox / "room-a" / "walk-2.csv")  # 30 m: fits ReadLimits, not the grid
    write_walk_csv(_corridor(40.0), inbox / "room-b" / "walk-1.csv")  # the only walk of its room
    s = nightly(str(inbox))
    assert (s.ingest.n_ingested, s.ingest.n_quarantined) == (3, 0)
    r = s.reconstruct
    assert (r.n_planned, r.n_rejected, r.n_failed) == (1, 1, 0)
    assert set(r.versions) == {"room-a"}
    assert "WalkTooLargeError" in r.rejected["room-b"]
    (what_a, why_a), (what_b, _) = sorted(r.quarantined.items())
    assert what_a.startswith("room-a: recording ") and what_b.startswith("room-b: recording ")
    assert "WalkTooLargeError: the walk spans" in why_a and "split the walk" in why_a
    with Repository.open(run_settings) as repo:
        (plan,) = repo.current_plans()
        assert (plan.room_key, plan.n_walks) == ("room-a", 1)
        quarantined = [q for q in repo.quarantined_recordings() if q.error and "WalkTooLargeError" in q.error]
        assert len(quarantined) == 2
    again = nightly(str(inbox))  # nothing new: no room is planned again, nothing quarantined again
    assert (again.reconstruct.n_rooms, again.reconstruct.quarantined) == (0, {})


@pytest.mark.parametrize("x_m", [1e308, 5e4])
def test_an_outlying_sample_is_quarantined_at_ingest_and_the_good_walk_lands(
    tmp_path: Path, run_settings: StorageSettings, x_m: float
) -> None:
    inbox = tmp_path / "inbox"
    (inbox / "room-a").mkdir(parents=True)
    good = room_walks(1, 2)
    write_walk_csv(good[0], inbox / "room-a" / "walk-1.csv")
    write_walk_csv(_spiked(good[1], x_m), inbox / "room-a" / "walk-2.csv")
    s = nightly(str(inbox))
    assert (s.ingest.n_ingested, s.ingest.n_quarantined, s.ingest.n_failed) == (1, 1, 0)
    why = s.ingest.quarantined[str(inbox / "room-a" / "walk-2.csv")]
    assert "(ReadLimits.max_extent_m)" in why and "remove its outlying samples" in why
    assert s.reconstruct.versions == {"room-a": 1}
