"""The flows deal their work into lanes, one task each: ingest its rooms, reconstruct its batches."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path
from uuid import UUID

import pytest
from prefect.client.orchestration import get_client
from prefect.client.schemas.filters import FlowRunFilter, FlowRunFilterId, FlowRunFilterParentFlowRunId

import flows.common
from flows.common import call_retrying, lanes
from flows.ingest import ingest
from flows.reconstruct import reconstruct
from tests.flows.helpers import make_inbox
from w2m_core.errors import InvalidInputError, StorageError

ROOT = Path(__file__).resolve().parents[2]


def _task_names(flow_run_id: UUID) -> list[str]:
    with get_client(sync_client=True) as client:
        tasks = client.read_task_runs(flow_run_filter=FlowRunFilter(id=FlowRunFilterId(any_=[flow_run_id])))
    return sorted(t.name for t in tasks)


def test_lanes_deal_batches_round_robin() -> None:
    batches = [["a"], ["b"], ["c", "d"], ["e"], ["f"]]
    assert lanes(batches, 2) == [[["a"], ["c", "d"], ["f"]], [["b"], ["e"]]]
    assert lanes(batches, 8) == [[b] for b in batches]  # never an empty lane
    assert lanes([], 4) == []


def test_call_retrying_retries_transient_failures_only(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(flows.common, "RETRY_DELAYS_S", [0.0, 0.0, 0.0])
    calls: list[int] = []

    def flaky() -> str:
        calls.append(1)
        if len(calls) < 3:
            raise StorageError("the database is busy")
        return "stored"

    assert call_retrying(flaky, "flaky") == "stored" and len(calls) == 3

    def bad_data() -> str:
        calls.append(1)
        raise InvalidInputError("this room's walks are bad")

    calls.clear()
    with pytest.raises(InvalidInputError):
        call_retrying(bad_data, "bad data")
    assert len(calls) == 1  # bad data is not tried again

    def away() -> str:
        calls.append(1)
        raise StorageError("the database is away")

    calls.clear()
    with pytest.raises(StorageError, match="away"):
        call_retrying(away, "away")
    assert len(calls) == 4  # the first attempt and three retries


@pytest.mark.usefixtures("prefect_api")
def test_one_lane_plans_its_batches_in_turn_and_a_damaged_one_fails_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(flows.common, "RETRY_DELAYS_S", [0.0, 0.0, 0.0])
    db = tmp_path / "plans.db"
    url, blobs = f"sqlite:///{db}", str(tmp_path / "blobs")
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 1 for k in "abcd"})
    assert ingest(str(inbox), url, blobs).n_ingested == 4
    with sqlite3.connect(db) as c:  # room-c's stored walk is damaged on disk
        c.execute(
            "UPDATE walks SET xy_m = x'00' WHERE room_id = (SELECT id FROM rooms WHERE room_key = 'room-c')"
        )

    state = reconstruct(url, blobs, batch_size=1, n_workers=1, pool="threads", return_state=True)
    s = state.result()
    assert (s.n_rooms, s.n_planned, s.n_failed) == (4, 3, 1)
    assert set(s.versions) == {"room-a", "room-b", "room-d"}  # the batches after the bad one went on
    assert "StorageError" in s.failed["room-c"] and "damaged" in s.failed["room-c"]

    # four batches, one lane: one task run, not four
    with get_client(sync_client=True) as client:
        parent = state.state_details.flow_run_id
        (sub,) = client.read_flow_runs(
            flow_run_filter=FlowRunFilter(parent_flow_run_id=FlowRunFilterParentFlowRunId(any_=[parent]))
        )
    assert _task_names(sub.id) == ["plan room-a (+3 rooms)"]

    # nothing of the failed room was stored: the next run tries it again, and only it
    again = reconstruct(url, blobs, batch_size=1, n_workers=1, pool="threads")
    assert (again.n_rooms, again.n_failed) == (1, 1) and set(again.failed) == {"room-c"}


@pytest.mark.usefixtures("prefect_api")
def test_a_batch_planned_on_worker_processes_imports_no_torch_here(tmp_path: Path) -> None:
    """The flow's process reads and stores; only its planning workers load torch and the models."""
    url, blobs = f"sqlite:///{tmp_path / 'plans.db'}", str(tmp_path / "blobs")
    assert ingest(str(make_inbox(tmp_path / "inbox", {"room-a": 1, "room-b": 2})), url, blobs).n_ingested == 3
    code = f"""
import sys
from flows.common import settings_for
from flows.planning import close_planning_pools
from flows.reconstruct import model_version, plan_rooms
from storage.model_files import DEFAULT_MODEL_DIR
model_version()
done = plan_rooms(["room-a", "room-b"], settings_for({url!r}, {blobs!r}), str(DEFAULT_MODEL_DIR), planners=1)
close_planning_pools()
print([(r.outcome, r.n_walks) for r in done], "torch" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[('planned', 1), ('planned', 2)] False"


@pytest.mark.usefixtures("prefect_api")
def test_ingest_stores_every_room_in_one_task_run_per_thread(tmp_path: Path) -> None:
    url, blobs = f"sqlite:///{tmp_path / 'plans.db'}", str(tmp_path / "blobs")
    inbox = make_inbox(tmp_path / "inbox", {f"room-{k}": 1 + k % 2 for k in range(6)})
    state = ingest(str(inbox), url, blobs, return_state=True)
    s = state.result()
    assert (s.n_ingested, s.n_failed) == (9, 0) and s.rooms == tuple(f"room-{k}" for k in range(6))
    names = _task_names(state.state_details.flow_run_id)
    lanes_ = [n for n in names if n.startswith("ingest ")]
    assert lanes_ == [  # six rooms dealt into four lanes: two of two rooms, two of one
        "ingest room-0 (+1 rooms)",
        "ingest room-1 (+1 rooms)",
        "ingest room-2 (+0 rooms)",
        "ingest room-3 (+0 rooms)",
    ], names
