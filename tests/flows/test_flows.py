"""The ingest, reconstruct and nightly flows on real files and a real database (SQLite here)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from flows.ingest import ingest
from flows.nightly import nightly
from flows.reconstruct import reconstruct
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import make_inbox, room_walks
from w2m_core.recordings import write_walk_csv

pytestmark = pytest.mark.usefixtures("prefect_api")


def _repo(data: Path) -> Repository:
    return Repository.open(StorageSettings(data_dir=data))


def test_nightly_canonical_inbox(tmp_path: Path, w2m_env: Path) -> None:
    """Three rooms, four good files and one broken: everything lands, the bad file is named."""
    inbox = make_inbox(
        tmp_path / "inbox", {"room-a": 1, "room-b": 1, "room-c": 2}, broken={"not-a-number.csv": "room-b"}
    )
    s = nightly(str(inbox))
    assert (s.ingest.n_files, s.ingest.n_ingested, s.ingest.n_quarantined, s.ingest.n_failed) == (5, 4, 1, 0)
    ((bad_url, why),) = s.ingest.quarantined.items()
    assert bad_url.endswith("room-b/not-a-number.csv") and "line 3" in why and "oops" in why
    assert s.reconstruct.n_planned == 3 and s.reconstruct.versions == {"room-a": 1, "room-b": 1, "room-c": 1}
    with _repo(w2m_env) as repo:
        c = repo.counts()
        assert c == {"rooms": 3, "recordings": 5, "quarantined": 1, "walks": 4, "plan_versions": 3}
        plan = repo.current_plan("room-c")
        assert plan is not None and plan.summary.n_walks == 2
        (q,) = repo.quarantined_recordings()
        assert q.room_key == "room-b" and "oops" in (q.error or "")
        assert repo.recording_bytes(q.recording_id).startswith(b"t_s,x_m,y_m")  # the bad file is kept

    # the same inbox again: every file seen before, no new version
    again = nightly(str(inbox))
    assert (again.ingest.n_skipped, again.ingest.n_ingested, again.reconstruct.n_rooms) == (5, 0, 0)
    with _repo(w2m_env) as repo:
        assert repo.counts()["plan_versions"] == 3


def test_reconstruct_work_follows_changed_rooms(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 1, "room-c": 1})
    nightly(str(inbox))
    # a new walk of room-b arrives (a renamed copy of a known file is not new)
    write_walk_csv(room_walks(1, 2)[1], inbox / "room-b" / "walk-2.csv")
    shutil.copy(inbox / "room-a" / "walk-1.csv", inbox / "room-a" / "copy-of-walk-1.csv")
    s = nightly(str(inbox))
    assert (s.ingest.n_ingested, s.ingest.n_skipped) == (1, 4)
    assert s.reconstruct.n_rooms == 1 and s.reconstruct.versions == {"room-b": 2}
    with _repo(w2m_env) as repo:
        assert [p.version for p in repo.plan_history("room-b")] == [1, 2]
        assert [p.version for p in repo.plan_history("room-a")] == [1]


def test_erasure_replans_only_that_room(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 2, "room-b": 1})
    (inbox / "room-a" / "walk-2.csv.meta.json").write_text(json.dumps({"contributor": "phone-42"}))
    nightly(str(inbox))
    with _repo(w2m_env) as repo:
        report = repo.forget_contributor("phone-42")
        assert report.rooms == ("room-a",) and report.n_walks == 1
    s = reconstruct()
    assert s.versions == {"room-a": 2}
    with _repo(w2m_env) as repo:
        cur = repo.current_plan("room-a")
        assert cur is not None and cur.summary.n_walks == 1 and not cur.summary.has_erased_inputs


def test_new_model_version_replans_every_room(tmp_path: Path, w2m_env: Path) -> None:
    from storage.models import DEFAULT_MODEL_DIR

    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 1})
    nightly(str(inbox))
    models = tmp_path / "models"
    shutil.copytree(DEFAULT_MODEL_DIR, models)
    card = json.loads((models / "card.json").read_text())
    card["version"] = card["version"] + "-retrained"
    (models / "card.json").write_text(json.dumps(card))
    s = reconstruct(model_dir=str(models))
    assert s.versions == {"room-a": 2, "room-b": 2}
    assert reconstruct(model_dir=str(models)).n_rooms == 0


def test_ingest_needs_an_inbox(w2m_env: Path) -> None:
    from w2m_core.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="W2M_INBOX"):
        ingest()
    with pytest.raises(InvalidInputError, match="not a folder"):
        ingest("/nonexistent/inbox")


def test_room_json_georeferences_the_room(tmp_path: Path, w2m_env: Path) -> None:
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1})
    (inbox / "room-a" / "room.json").write_text(
        json.dumps(
            {
                "site": "campus",
                "building": "B1",
                "anchor_lon_deg": 8.54,
                "anchor_lat_deg": 47.37,
                "heading_deg": 30,
            }
        )
    )
    nightly(str(inbox))
    with _repo(w2m_env) as repo:
        room = repo.get_room("room-a")
        assert room.is_georeferenced and room.heading_deg == 30
        (summary,) = repo.current_plans_in_bbox(8.5, 47.3, 8.6, 47.4)
        assert summary.room_key == "room-a"


def test_a_room_too_large_for_the_grid_is_rejected_and_the_batch_goes_on(
    tmp_path: Path, w2m_env: Path
) -> None:
    from tests.common import straight_walk

    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1, "room-c": 1})
    (inbox / "room-b").mkdir()
    write_walk_csv(straight_walk(40.0), inbox / "room-b" / "corridor.csv")  # 40 m: larger than the 16 m grid
    # a walk with one finite sample at 1e308 m, let through ingest's limits here; planning refuses it
    # (its recording is quarantined, tests/flows/test_unfit_walks.py), and the batch goes on
    from tests.common import rectangle_loop
    from w2m_core.recordings import ReadLimits
    from w2m_core.types import Walk

    loop = rectangle_loop(4.0, 3.0)
    xy = loop.xy_m.copy()
    xy[10] = (1e308, 0.0)
    (inbox / "room-d").mkdir()
    write_walk_csv(Walk(loop.t_s, xy), inbox / "room-d" / "spike.csv")
    s = nightly(str(inbox), batch_size=8, limits=ReadLimits(max_extent_m=float("inf")))
    assert s.reconstruct.versions == {"room-a": 1, "room-c": 1}
    assert (
        sorted(s.reconstruct.rejected) == ["room-b", "room-d"] and "grid" in s.reconstruct.rejected["room-b"]
    )
    assert "outlying samples" in s.reconstruct.rejected["room-d"]
    assert s.reconstruct.n_failed == 0 and len(s.reconstruct.quarantined) == 2


def test_ingest_reads_an_fsspec_inbox(w2m_env: Path) -> None:
    import fsspec

    fs = fsspec.filesystem("memory")
    local = make_inbox(w2m_env.parent / "local-inbox", {"room-a": 2}, broken={"empty.csv": "room-a"})
    for p in sorted(local.rglob("*")):
        if p.is_file():
            fs.pipe_file(f"/w2m-inbox/{p.relative_to(local).as_posix()}", p.read_bytes())
    s = ingest("memory://w2m-inbox")
    assert (s.n_ingested, s.n_quarantined) == (2, 1)
    assert list(s.quarantined) == ["memory:///w2m-inbox/room-a/empty.csv"]
    assert "empty" in s.quarantined["memory:///w2m-inbox/room-a/empty.csv"]


def test_ingest_records_which_walks_are_north_up(tmp_path: Path, w2m_env: Path) -> None:
    """A phone log (rotation-vector headings) is north-up, a trajectory file is not; reconstruct reads it."""
    import numpy as np

    from w2m_core.synth.imu import simulate_imu, write_android_log

    (walk,) = room_walks(0, 1, 7)
    room = tmp_path / "inbox" / "room-a"
    room.mkdir(parents=True)
    write_android_log(simulate_imu(walk, np.random.default_rng(1)), room / "a-phone.txt.gz")
    write_walk_csv(walk, room / "b-odometry.csv")
    s = nightly(str(tmp_path / "inbox"))
    assert (s.ingest.n_ingested, s.reconstruct.n_planned) == (2, 1)
    with _repo(w2m_env) as repo:
        walks = repo.walks_of_room("room-a")
        assert [w.frame.north_up for w in walks] == [True, False]
        assert all("north_up" not in w.odometry for w in walks)  # a typed column, not a JSON key
        plan = repo.current_plan("room-a")
        assert plan is not None and plan.summary.n_walks == 2


def test_georeferenced_trajectories_are_fused_through_their_anchors(tmp_path: Path, w2m_env: Path) -> None:
    """A loop and its first three sides, as lon/lat trajectories: the U fits the loop two ways, so
    only its georeference lets reconstruct fuse it; ingest keeps each walk's anchor."""

    from tests.common import rectangle_loop
    from w2m_core.geo import GeoAnchor, local_m_to_lonlat
    from w2m_core.types import Walk

    loop = rectangle_loop(6.0, 3.0)
    k = int(loop.n_samples * 15 / 18)
    u = Walk(loop.t_s[:k], loop.xy_m[:k])
    anchor = GeoAnchor(8.5417, 47.3769)
    room = tmp_path / "inbox" / "room-geo"
    room.mkdir(parents=True)
    for name, w in (("a-loop", loop), ("b-u", u)):
        lonlat = local_m_to_lonlat(anchor, w.xy_m).tolist()
        rows = "".join(f"{t!r},{lo!r},{la!r}\n" for t, (lo, la) in zip(w.t_s.tolist(), lonlat, strict=True))
        (room / f"{name}.csv").write_text("t_s,lon_deg,lat_deg\n" + rows)
    # the same two walks in local metres, each in a frame of its own (no georeference)
    plain = tmp_path / "inbox" / "room-plain"
    plain.mkdir()
    write_walk_csv(loop, plain / "a-loop.csv")
    write_walk_csv(Walk(u.t_s, u.xy_m[:, ::-1] * [1.0, -1.0] + 40.0), plain / "b-u.csv")  # turned, moved
    s = nightly(str(tmp_path / "inbox"))
    assert (s.ingest.n_ingested, s.reconstruct.n_planned) == (4, 2)
    with _repo(w2m_env) as repo:
        frames = [w.frame for w in repo.walks_of_room("room-geo")]
        assert [f.north_up for f in frames] == [True, True]
        assert frames[0].anchor is not None and frames[1].anchor is not None
        assert frames[0].anchor.lon_deg == pytest.approx(anchor.lon_deg)  # the loop starts at the origin
        assert frames[1].anchor.lat_deg == pytest.approx(anchor.lat_deg)
        geo, flat = repo.current_plan("room-geo"), repo.current_plan("room-plain")
        assert geo is not None and flat is not None
        assert geo.plan.registration is not None and geo.plan.registration.walks_not_fused == ()
        assert flat.plan.registration is not None and flat.plan.registration.walks_not_fused == (1,)
        assert "walks_not_fused" not in flat.plan.extra  # typed columns, not the JSON of extra


def test_a_lonlat_walk_in_a_georeferenced_room_is_placed_by_its_anchor(tmp_path: Path, w2m_env: Path) -> None:
    """The room's frame: east/north of its anchor turned by its heading; a lon/lat walk starting 5 m
    east and 2 m north of that anchor lands there, and its plan with it."""
    import numpy as np
    from shapely.geometry import Point

    from tests.common import rectangle_loop
    from w2m_core.geo import GeoAnchor, local_m_to_lonlat

    anchor, heading_deg = GeoAnchor(8.5417, 47.3769), 30.0
    loop = rectangle_loop(5.0, 3.0)
    room = tmp_path / "inbox" / "room-anchored"
    room.mkdir(parents=True)
    (room / "room.json").write_text(
        json.dumps(
            {"anchor_lon_deg": anchor.lon_deg, "anchor_lat_deg": anchor.lat_deg, "heading_deg": heading_deg}
        )
    )
    lonlat = local_m_to_lonlat(anchor, loop.xy_m + np.array([5.0, 2.0])).tolist()
    rows = "".join(f"{t!r},{lo!r},{la!r}\n" for t, (lo, la) in zip(loop.t_s.tolist(), lonlat, strict=True))
    (room / "loop.csv").write_text("t_s,lon_deg,lat_deg\n" + rows)
    s = nightly(str(tmp_path / "inbox"))
    assert (s.ingest.n_ingested, s.reconstruct.n_planned) == (1, 1)
    b = np.radians(heading_deg)
    turn = np.array([[np.cos(b), -np.sin(b)], [np.sin(b), np.cos(b)]])  # east/north -> room frame
    with _repo(w2m_env) as repo:
        (walk,) = repo.walks_of_room("room-anchored")
        np.testing.assert_allclose(walk.to_room.apply(np.zeros((1, 2)))[0], turn @ [5.0, 2.0], atol=1e-3)
        plan = repo.current_plan("room-anchored")
        assert plan is not None
        assert plan.plan.footprint.contains(Point(*(turn @ [7.5, 3.5])))  # the loop's centre, room frame
