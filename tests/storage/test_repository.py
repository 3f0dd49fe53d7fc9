"""The repository on both backends: round trips, versioning, duplicates, crashes."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from shapely import affinity
from sqlalchemy import Engine, func, select
from sqlalchemy.exc import IntegrityError, OperationalError

from storage import schema
from storage.records import PlanToSave, SavedPlan
from storage.repository import Repository, hash_params
from storage.repository._rows import grid_row
from tests.common import rectangle_loop
from tests.storage.helpers import KEY, box_plan, ingest_walk
from w2m_core.errors import InvalidInputError, StorageError
from w2m_core.geo import GeoAnchor, Georeference
from w2m_core.params import GridParams
from w2m_core.pipeline import plan_walks
from w2m_core.types import RigidTransform

P = hash_params(GridParams())
ROOM = Georeference(8.5417, 47.3769, heading_deg=90.0)
ANCHOR = GeoAnchor(8.5418, 47.3770)
"""A walk's anchor (its frame's WGS84 origin) about 8 m east and 11 m north of ROOM's."""


def _count(engine: Engine, table: type) -> int:
    with engine.connect() as c:
        return int(c.scalar(select(func.count()).select_from(table)) or 0)


def test_a_core_plan_round_trips(repo: Repository) -> None:
    plan = plan_walks([rectangle_loop()])
    w = ingest_walk(repo, "r1")
    saved = repo.save_plan("r1", plan, walk_ids=[w], param_hash=P)
    assert (saved.version, saved.created) == (1, True)
    stored = repo.current_plan("r1")
    assert stored is not None
    got = stored.plan
    assert got.footprint.equals_exact(plan.footprint, 1e-12)
    assert len(got.doors) == len(plan.doors)
    assert (
        got.furniture.equals_exact(plan.furniture, 1e-12) or got.furniture.is_empty == plan.furniture.is_empty
    )
    assert np.array_equal(got.grid.cells, plan.grid.cells)
    assert np.array_equal(got.grid.seg_h, plan.grid.seg_h) and np.array_equal(got.grid.seg_v, plan.grid.seg_v)
    assert got.transform == plan.transform
    assert got.model_version == plan.model_version
    assert stored.walk_ids == (w,)
    assert stored.summary.area_m2 == pytest.approx(plan.footprint.area)


def test_confidence_arrays_round_trip_bit_exactly(repo: Repository) -> None:
    plan = box_plan(seed=7)
    w = ingest_walk(repo, "r1")
    repo.save_plan("r1", plan, walk_ids=[w], param_hash=P)
    stored = repo.current_plan("r1")
    assert stored is not None and stored.plan.confidence is not None and plan.confidence is not None
    for name in ("interior_prob", "furniture_prob", "door_prob_h", "door_prob_v"):
        a, b = getattr(plan.confidence, name), getattr(stored.plan.confidence, name)
        assert b.dtype == np.float32 and b.shape == a.shape
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32)), name
    assert stored.plan.door_confidences == plan.door_confidences
    assert stored.plan.extra == {"note": "hand-made"}


def test_same_inputs_again_create_nothing(repo: Repository, engine: Engine) -> None:
    w = ingest_walk(repo, "r1")
    first = repo.save_plan("r1", box_plan(), walk_ids=[w], param_hash=P)
    again = repo.save_plan("r1", box_plan(confidence=0.1), walk_ids=[w], param_hash=P)
    assert again.created is False and again.version == first.version == 1 and again.plan_id == first.plan_id
    assert _count(engine, schema.FloorPlanRow) == 1


def test_new_version_when_model_parameters_or_walks_change(repo: Repository) -> None:
    w1 = ingest_walk(repo, "r1", salt="1")
    w2 = ingest_walk(repo, "r1", salt="2")
    versions = [
        repo.save_plan("r1", box_plan(), walk_ids=[w1], param_hash=P).version,
        repo.save_plan("r1", box_plan(model_version="test-2"), walk_ids=[w1], param_hash=P).version,
        repo.save_plan("r1", box_plan(model_version="test-2"), walk_ids=[w1], param_hash="other").version,
        repo.save_plan(
            "r1", box_plan(model_version="test-2", n_walks=2), walk_ids=[w1, w2], param_hash="other"
        ).version,
        repo.save_plan(
            "r1", box_plan(model_version="test-2", n_walks=2), walk_ids=[w2, w1], param_hash="other"
        ).version,
    ]
    assert versions == [1, 2, 3, 4, 4]
    hist = repo.plan_history("r1")
    assert [h.version for h in hist] == [1, 2, 3, 4]
    current = repo.current_plan("r1")
    assert current is not None and current.version == 4
    assert repo.plan_version("r1", 1).plan.model_version == "test-1"


def test_save_plan_rejects_foreign_walks_and_wrong_counts(repo: Repository) -> None:
    w_other = ingest_walk(repo, "other")
    w = ingest_walk(repo, "r1")
    with pytest.raises(InvalidInputError, match="not stored walks of room"):
        repo.save_plan("r1", box_plan(), walk_ids=[w_other], param_hash=P)
    with pytest.raises(InvalidInputError, match="walks"):
        repo.save_plan("r1", box_plan(), walk_ids=[w, w_other], param_hash=P)
    with pytest.raises(InvalidInputError, match="no room"):
        repo.save_plan("nope", box_plan(), walk_ids=[w], param_hash=P)


def test_duplicate_uploads_give_one_recording(repo: Repository, engine: Engine) -> None:
    repo.ensure_room("r1")
    walk = rectangle_loop()
    a, wa = repo.ingest_recording("r1", b"same bytes", format="csv", contributor="device-A", walk=walk)
    b, wb = repo.ingest_recording("r1", b"same bytes", format="csv", contributor="device-A", walk=walk)
    assert a.created and not b.created and a.recording_id == b.recording_id
    assert wa is not None and wb is not None and wa.walk_id == wb.walk_id
    assert _count(engine, schema.RecordingRow) == 1
    assert repo.recording_bytes(a.recording_id) == b"same bytes"
    assert a.contributor_id != "device-A" and len(a.contributor_id) == 64
    assert a.sha256 == hashlib.sha256(b"same bytes").hexdigest()


def test_quarantined_recordings_keep_their_error_and_give_no_walks(repo: Repository) -> None:
    repo.ensure_room("r1")
    bad = b"t_s,x_m\n1,oops"
    rec, walk = repo.ingest_recording("r1", bad, format="csv", contributor="d", error="line 2: x")
    assert rec.status == "quarantined" and rec.error == "line 2: x" and walk is None
    # the same bytes again, now with a walk, stay quarantined and give none
    again, walk = repo.ingest_recording("r1", bad, format="csv", contributor="d", walk=rectangle_loop())
    assert again.recording_id == rec.recording_id and again.status == "quarantined" and walk is None
    ok, _ = repo.ingest_recording("r1", b"good", format="csv", contributor="d", walk=rectangle_loop())
    repo.quarantine_recording(ok.recording_id, "odometry diverged")
    assert repo.get_recording(ok.recording_id).status == "quarantined"
    assert repo.walks_of_room("r1") == []
    with pytest.raises(InvalidInputError, match="either the walk"):
        repo.ingest_recording("r1", b"both", format="csv", contributor="d", walk=rectangle_loop(), error="x")


def test_walks_round_trip_with_their_trim_odometry_and_room_transform(repo: Repository) -> None:
    repo.ensure_room("r1")
    walk = rectangle_loop()
    _, a = repo.ingest_recording(
        "r1",
        b"x",
        format="android-log",
        contributor="d",
        walk=walk,
        trim_start_s=0.5,
        trim_end_s=9.0,
        odometry={"n_steps": 3},
    )
    again, b = repo.ingest_recording("r1", b"x", format="android-log", contributor="d", walk=walk)
    assert a is not None and b is not None and a.walk_id == b.walk_id and not again.created
    assert a.to_room.is_identity
    (got,) = repo.walks_of_room("r1")
    assert np.array_equal(got.walk.t_s, walk.t_s) and np.array_equal(got.walk.xy_m, walk.xy_m)
    assert got.trim_start_s == 0.5 and got.trim_end_s == 9.0 and got.odometry == {"n_steps": 3}
    # a plan that registered a second walk stores that walk's frame, read back as it was given
    t = RigidTransform(0.3, (1.0, 2.0), (5.0, -1.0))
    w2 = ingest_walk(repo, "r1")
    repo.save_plan(
        "r1", box_plan(n_walks=2), walk_ids=[a.walk_id, w2], param_hash=P, walk_frames=[RigidTransform(), t]
    )
    assert {w.walk_id: w.to_room for w in repo.walks_of_room("r1")} == {a.walk_id: a.to_room, w2: t}


def test_plans_are_stored_in_the_room_frame(repo: Repository) -> None:
    """An anchored walk in a georeferenced room is placed by its anchor; the plan follows it."""
    repo.ensure_room("r1", ROOM)
    w = ingest_walk(repo, "r1", anchor=ANCHOR)
    plan = box_plan()
    repo.save_plan("r1", plan, walk_ids=[w], param_hash=P)
    (walk,) = repo.walks_of_room("r1")
    t = walk.to_room
    assert t == ROOM.frame_of(ANCHOR)
    assert t.rotation_rad == pytest.approx(np.pi / 2) and min(np.abs(t.apply(np.zeros((1, 2)))[0])) > 5.0
    stored = repo.current_plan("r1")
    assert stored is not None
    expected = affinity.affine_transform(plan.footprint, t.shapely_coefficients())
    assert stored.plan.footprint.equals_exact(expected, 1e-9)
    # the stored transform maps room-frame geometry onto the same grid the walk-frame plan used
    p_walk = np.array([[1.0, 1.0]])
    p_room = t.apply(p_walk)
    assert np.allclose(stored.plan.transform.apply(p_room), plan.transform.apply(p_walk))


def test_georeferenced_rooms_get_wgs84_geometry_and_bbox_queries(repo: Repository) -> None:
    repo.ensure_room("zurich", Georeference(8.5417, 47.3769, heading_deg=30.0), site="ETH", building="HG")
    repo.ensure_room("bern", Georeference(7.4474, 46.9480))
    for key in ("zurich", "bern"):
        repo.save_plan(key, box_plan(), walk_ids=[ingest_walk(repo, key)], param_hash=P)
    repo.ensure_room("local")
    repo.save_plan("local", box_plan(), walk_ids=[ingest_walk(repo, "local")], param_hash=P)
    hits = repo.current_plans_in_bbox(8.54, 47.37, 8.55, 47.38)
    assert [h.room_key for h in hits] == ["zurich"]
    assert [h.room_key for h in repo.current_plans_in_bbox(7.0, 46.0, 9.0, 48.0)] == ["bern", "zurich"]
    assert repo.current_plans_in_bbox(0.0, 0.0, 1.0, 1.0) == []
    assert len(repo.current_plans()) == 3


def test_a_failure_in_the_middle_of_a_plan_leaves_nothing(
    repo: Repository, engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    w = ingest_walk(repo, "r1")
    repo.save_plan("r1", box_plan(), walk_ids=[w], param_hash=P)

    def boom(*args: object) -> None:
        raise RuntimeError("power cut")

    monkeypatch.setattr("storage.repository._plans.grid_row", boom)  # after the plan, door and walk rows
    with pytest.raises(RuntimeError, match="power cut"):
        repo.save_plan("r1", box_plan(model_version="test-2"), walk_ids=[w], param_hash=P)
    for table, n in (
        (schema.FloorPlanRow, 1),
        (schema.PlanDoorRow, 1),
        (schema.PlanFurnitureRow, 1),
        (schema.PlanWalkRow, 1),
        (schema.ConfidenceGridRow, 1),
    ):
        assert _count(engine, table) == n, table
    monkeypatch.undo()
    assert repo.save_plan("r1", box_plan(model_version="test-2"), walk_ids=[w], param_hash=P).version == 2


def test_a_killed_writer_leaves_no_half_plan(
    repo: Repository, engine: Engine, db_url: str, tmp_path: Path
) -> None:
    w = ingest_walk(repo, "r1")
    script = textwrap.dedent(
        f"""
        import os
        import storage.repository._plans as plans
        from storage.blobs import LocalBlobStore
        from storage.engine import make_engine
        from storage.repository import Repository
        from tests.storage.helpers import box_plan

        def die(*args):
            os._exit(3)  # no rollback, no cleanup: as if the machine lost power

        plans.grid_row = die
        repo = Repository(make_engine({db_url!r}), LocalBlobStore({str(tmp_path / "blobs")!r}), {KEY!r})
        repo.save_plan("r1", box_plan(), walk_ids=[{w}], param_hash="p")
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=Path(__file__).resolve().parents[2], timeout=120
    )
    assert proc.returncode == 3
    assert (
        _count(engine, schema.FloorPlanRow) == 0
        and _count(engine, schema.PlanDoorRow) == 0
        and _count(engine, schema.PlanWalkRow) == 0
    )
    assert repo.save_plan("r1", box_plan(), walk_ids=[w], param_hash="p").version == 1


def test_damaged_arrays_raise_storage_error() -> None:
    from storage.columns import decode_array, encode_array

    blob = encode_array(np.arange(6, dtype=np.int16).reshape(2, 3))
    assert np.array_equal(decode_array(blob), np.arange(6).reshape(2, 3))
    with pytest.raises(StorageError):
        decode_array(b"nope" + blob[4:])
    with pytest.raises(StorageError):
        decode_array(blob[:-3])
    with pytest.raises(StorageError, match="dtype"):
        encode_array(np.array([object()]))


def test_a_walk_frame_left_as_none_keeps_the_walks_stored_frame(repo: Repository) -> None:
    """A walk the plan did not fuse (its pose only a guess) keeps its to_room; the others are updated."""
    repo.ensure_room("r1", ROOM)
    ids = [ingest_walk(repo, "r1", salt=str(k), anchor=ANCHOR) for k in range(3)]
    kept = RigidTransform(0.3, (1.0, 1.0), (5.0, 5.0))
    repo.save_plan(
        "r1", box_plan(n_walks=3), walk_ids=ids, param_hash=P, walk_frames=[RigidTransform(), kept, kept]
    )
    before = {w.walk_id: w.to_room for w in repo.walks_of_room("r1")}
    first = before[ids[0]]  # placed by its anchor
    assert not first.is_identity and np.allclose(before[ids[2]].matrix, first.matrix @ kept.matrix)
    moved = RigidTransform(0.5, (0.0, 0.0), (2.0, -1.0))
    repo.save_plan(
        "r1",
        box_plan(n_walks=3, model_version="test-2"),
        walk_ids=ids,
        param_hash=P,
        walk_frames=[RigidTransform(), moved, None],
    )
    got = {w.walk_id: w.to_room for w in repo.walks_of_room("r1")}
    assert got[ids[0]] == first and got[ids[2]] == before[ids[2]]
    assert np.allclose(got[ids[1]].matrix, first.matrix @ moved.matrix)


CLASH = IntegrityError(
    "INSERT", {}, Exception("UNIQUE constraint failed: floor_plans.room_id, floor_plans.version")
)
OTHER = IntegrityError("INSERT", {}, Exception("NOT NULL constraint failed: floor_plans.area_m2"))
LOCKED = OperationalError("BEGIN", {}, Exception("database is locked"))


@pytest.mark.parametrize(
    ("write", "error", "raised", "match", "attempts"),
    [
        ("plan", CLASH, StorageError, "after 3 attempts", 3),
        ("plan", LOCKED, StorageError, "after 3 attempts", 3),
        ("plan", OTHER, StorageError, "cannot store the plan of room 'r1'", 1),
        ("room", OTHER, IntegrityError, "NOT NULL", 3),
        ("room", LOCKED, StorageError, "the database failed", 3),
        ("recording", OTHER, IntegrityError, "NOT NULL", 3),
        ("recording", LOCKED, OperationalError, "locked", 1),
    ],
)
def test_each_write_retries_its_own_failures(
    repo: Repository,
    monkeypatch: pytest.MonkeyPatch,
    write: str,
    error: Exception,
    raised: type[Exception],
    match: str,
    attempts: int,
) -> None:
    """Plans retry version clashes and transient failures; rooms retry both but re-raise the last;
    recordings retry only a duplicate upload (an integrity error)."""
    w = ingest_walk(repo, "r1")
    repo.max_retries = 3
    calls: list[int] = []

    @contextmanager
    def failing_write() -> Iterator[object]:
        calls.append(1)
        raise error
        yield

    writes = {
        "plan": lambda: repo.save_plan("r1", box_plan(), walk_ids=[w], param_hash=P),
        "room": lambda: repo.ensure_room("r2"),
        "recording": lambda: repo.ingest_recording(
            "r1", b"new", format="csv", contributor="d", walk=rectangle_loop()
        ),
    }
    monkeypatch.setattr(repo, "_write", failing_write)
    with pytest.raises(raised, match=match):
        writes[write]()
    assert len(calls) == attempts


def test_no_attempts_left_gives_up_with_a_storage_error(repo: Repository) -> None:
    repo.max_retries = 0
    with pytest.raises(StorageError, match="could not create room 'r1'"):
        repo.ensure_room("r1")


def test_save_plans_writes_a_batch_and_keeps_out_the_wrong_ones(repo: Repository, engine: Engine) -> None:
    w1, w2 = ingest_walk(repo, "r1"), ingest_walk(repo, "r2")
    ingest_walk(repo, "other")
    repo.save_plan("r2", box_plan(), walk_ids=[w2], param_hash=P)  # r2 already has these inputs
    got = repo.save_plans(
        [
            PlanToSave("r1", box_plan(), [w1]),
            PlanToSave("r1x", box_plan(), [w1]),  # no such room
            PlanToSave("r2", box_plan(), [w2]),
            PlanToSave("other", box_plan(), [w1]),  # a walk of another room
        ],
        param_hash=P,
    )
    assert isinstance(got[0], SavedPlan) and got[0].created and got[0].version == 1
    assert isinstance(got[1], InvalidInputError) and "no room" in str(got[1])
    assert isinstance(got[2], SavedPlan) and not got[2].created and got[2].version == 1
    assert isinstance(got[3], InvalidInputError) and "not stored walks of room" in str(got[3])
    assert _count(engine, schema.FloorPlanRow) == 2
    current = repo.current_plan("r1")
    assert current is not None and current.walk_ids == (w1,)
    assert repo.save_plans([], param_hash=P) == []


def test_a_room_twice_in_one_batch_gets_two_versions_in_order(repo: Repository, engine: Engine) -> None:
    w1, w2 = ingest_walk(repo, "r1"), ingest_walk(repo, "r2")
    jobs = [
        PlanToSave("r1", box_plan(), [w1]),
        PlanToSave("r2", box_plan(n_doors=2), [w2]),
        PlanToSave("r1", box_plan(model_version="test-2", n_doors=2), [w1]),  # r1 again: after the first
        PlanToSave("r1", box_plan(model_version="test-2"), [w1]),  # the same inputs as the one before
    ]
    got = repo.save_plans(jobs, param_hash=P)
    assert [(s.room_key, s.version, s.created) for s in got if isinstance(s, SavedPlan)] == [
        ("r1", 1, True),
        ("r2", 1, True),
        ("r1", 2, True),
        ("r1", 2, False),
    ]
    assert [len(repo.plan_version("r1", v).plan.doors) for v in (1, 2)] == [1, 2]
    r2 = repo.current_plan("r2")
    assert r2 is not None and len(r2.plan.doors) == 2
    for table, n in ((schema.FloorPlanRow, 3), (schema.PlanDoorRow, 5), (schema.ConfidenceGridRow, 3)):
        assert _count(engine, table) == n, table
    # again: each is compared with its room's newest version, which the one before it just changed
    again = repo.save_plans(jobs[:3], param_hash=P)
    assert [(s.version, s.created) for s in again if isinstance(s, SavedPlan)] == [
        (3, True),
        (1, False),
        (4, True),
    ]


def test_a_failure_in_a_batch_of_plans_leaves_none_of_them(
    repo: Repository, engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    walks = [ingest_walk(repo, f"r{k}") for k in range(3)]
    calls = {"n": 0}
    real = grid_row

    def boom_on_third(*args: object) -> object:
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("power cut")
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr("storage.repository._plans.grid_row", boom_on_third)
    jobs = [PlanToSave(f"r{k}", box_plan(), [w]) for k, w in enumerate(walks)]
    with pytest.raises(RuntimeError, match="power cut"):
        repo.save_plans(jobs, param_hash=P)
    assert _count(engine, schema.FloorPlanRow) == 0
    monkeypatch.undo()
    assert [s.version for s in repo.save_plans(jobs, param_hash=P) if isinstance(s, SavedPlan)] == [1, 1, 1]


def test_walks_of_rooms_reads_each_rooms_walks_as_walks_of_room(repo: Repository) -> None:
    a1, a2 = ingest_walk(repo, "ra", salt="1"), ingest_walk(repo, "ra", salt="2")
    b1 = ingest_walk(repo, "rb")
    repo.ensure_room("empty")
    got = repo.walks_of_rooms(["rb", "ra", "empty", "ra"])
    assert list(got) == ["rb", "ra", "empty"]
    assert [w.walk_id for w in got["ra"]] == [a1, a2] and [w.walk_id for w in got["rb"]] == [b1]
    assert got["empty"] == []
    assert [w.walk_id for w in repo.walks_of_room("ra")] == [a1, a2]
    with pytest.raises(InvalidInputError, match=r"no rooms \['x', 'y'\]"):
        repo.walks_of_rooms(["ra", "y", "x"])
    with pytest.raises(InvalidInputError, match="no room 'x'"):
        repo.walks_of_room("x")


def test_fused_walk_counts_count_only_the_walks_that_gave_evidence(repo: Repository) -> None:
    from w2m_core.pipeline import plan_prepared, prepare_walks
    from w2m_core.types import Walk

    repo.ensure_room("r-fused")
    ids = [ingest_walk(repo, "r-fused", salt=f"fused-{k}") for k in range(2)]
    loop = rectangle_loop(6.0, 3.0)
    segment = Walk(np.arange(41) * 0.1, np.c_[np.linspace(30.0, 32.0, 41), np.full(41, 30.0)])
    ambiguous = plan_prepared([prepare_walks([loop, segment], min_margin=0.02)])[0]
    assert ambiguous.registration is not None and ambiguous.registration.walks_not_fused == (1,)
    two = repo.save_plan("r-fused", ambiguous, walk_ids=ids, param_hash="p")
    one = repo.save_plan("r-fused", plan_walks([loop]), walk_ids=ids[:1], param_hash="q")
    assert repo.fused_walk_counts([two.plan_id, one.plan_id]) == {two.plan_id: 1, one.plan_id: 1}
    assert repo.fused_walk_counts([]) == {}
