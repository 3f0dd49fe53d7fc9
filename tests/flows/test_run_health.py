"""Runs left RUNNING by a killed process are marked Crashed by the next flow's start (flows.run_health)."""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from uuid import UUID

import pytest

from flows import run_health
from flows.ingest import ingest
from flows.reconstruct import plan_batches, reconstruct
from flows.run_health import ProcessRecord, process_start, process_state, record_and_sweep, this_process
from tests.flows.helpers import count_rows, make_inbox, run_w2m_and_kill

HOST = socket.gethostname()
LINUX = Path("/proc/self/stat").exists()


@pytest.fixture
def sleeper() -> Iterator[subprocess.Popen[bytes]]:
    """A live child process (killed and reaped at the end)."""
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    yield proc
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=30)


def _dead_record(proc: subprocess.Popen[bytes]) -> ProcessRecord:
    """The record of ``proc`` taken while it ran, after it was killed and reaped."""
    rec = ProcessRecord(HOST, proc.pid, process_start(proc.pid) or "")
    proc.kill()
    proc.wait(timeout=30)
    return rec


# ---------------------------------------------------------------- is the recorded process gone


def test_this_process_is_alive() -> None:
    me = this_process()
    assert (me.host, me.pid) == (HOST, os.getpid())
    assert process_state(me) == "alive"
    assert process_state(me, HOST) == "alive"


def test_a_live_child_with_its_recorded_start_is_alive(sleeper: subprocess.Popen[bytes]) -> None:
    rec = ProcessRecord(HOST, sleeper.pid, process_start(sleeper.pid) or "")
    assert process_state(rec) == "alive"


def test_a_dead_pid_is_gone(sleeper: subprocess.Popen[bytes]) -> None:
    rec = _dead_record(sleeper)
    assert process_start(rec.pid) is None or rec.started not in ("", process_start(rec.pid))
    assert process_state(rec) == "gone"
    assert process_start(0) is None and process_start(-5) is None


@pytest.mark.skipif(not LINUX, reason="the process start is read from /proc")
def test_a_live_pid_started_at_another_time_is_gone() -> None:
    me = this_process()
    assert me.started  # ticks since boot @ boot id
    reused = ProcessRecord(HOST, me.pid, "1@" + me.started.partition("@")[2])
    assert process_state(reused) == "gone"
    assert process_state(ProcessRecord(HOST, me.pid, me.started + "0")) == "gone"


@pytest.mark.skipif(not LINUX, reason="zombies are seen in /proc")
def test_a_zombie_is_gone(sleeper: subprocess.Popen[bytes]) -> None:
    rec = ProcessRecord(HOST, sleeper.pid, process_start(sleeper.pid) or "")
    os.kill(sleeper.pid, signal.SIGKILL)  # killed, not reaped: a zombie
    deadline = time.monotonic() + 30
    while process_start(sleeper.pid) is not None:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert process_state(rec) == "gone"


def test_a_run_of_another_host_is_left_alone(sleeper: subprocess.Popen[bytes]) -> None:
    rec = _dead_record(sleeper)
    elsewhere = ProcessRecord(HOST + "-other", rec.pid, rec.started)
    assert process_state(elsewhere) == "elsewhere"
    assert process_state(rec, host=HOST + "-other") == "elsewhere"
    assert process_state(ProcessRecord("other", os.getpid(), this_process().started)) == "elsewhere"


def test_the_record_round_trips_through_labels_and_garbage_is_no_record() -> None:
    rec = ProcessRecord("box-1.lan", 1234, "5678@abc")
    labels: dict[str, object] = {"prefect.flow.id": "x", **rec.labels()}
    assert ProcessRecord.from_labels(labels) == rec
    assert rec.describe() == "pid 1234 on host box-1.lan"
    assert ProcessRecord.from_labels({}) is None  # a run of an older walk2map
    assert ProcessRecord.from_labels({**labels, run_health.LABEL_PID: "12a"}) is None
    assert ProcessRecord.from_labels({**labels, run_health.LABEL_PID: "0"}) is None
    assert ProcessRecord.from_labels({**labels, run_health.LABEL_HOST: ""}) is None
    no_start = {k: v for k, v in labels.items() if k != run_health.LABEL_STARTED}
    assert ProcessRecord.from_labels(no_start) == ProcessRecord("box-1.lan", 1234, "")


def test_outside_a_flow_run_nothing_happens() -> None:
    assert record_and_sweep() == ()


# ---------------------------------------------------------------- against the session's Prefect server


def _client() -> Any:
    from prefect import get_client

    return get_client(sync_client=True)


def _probe_flow() -> Any:
    """A flow of another name that sweeps (its own run is never marked), returning what was marked."""
    from prefect import flow
    from prefect.context import FlowRunContext

    @flow(name="w2m-sweep-probe")
    def probe() -> tuple[str, ...]:
        ctx = FlowRunContext.get()
        assert ctx is not None and ctx.flow_run is not None
        with _client() as client:
            return run_health.mark_gone_runs(client, ctx.flow_run)

    return probe


@pytest.mark.usefixtures("prefect_api")
def test_the_sweep_marks_only_runs_whose_process_on_this_host_is_gone(
    sleeper: subprocess.Popen[bytes],
) -> None:
    from prefect import task
    from prefect.client.schemas.objects import StateType
    from prefect.states import Running

    dead = _dead_record(sleeper)

    @task(name="w2m-probe-task")
    def probe_task() -> None:
        return None

    with _client() as client:

        def running(labels: dict[str, str] | None) -> UUID:
            run = client.create_flow_run(ingest, state=Running())
            if labels is not None:
                client.update_flow_run_labels(run.id, dict(labels))
            return run.id

        gone = running(dead.labels())
        elsewhere = running(ProcessRecord(HOST + "-other", dead.pid, dead.started).labels())
        unrecorded = running(None)
        alive = running(this_process().labels())
        task_run = client.create_task_run(probe_task, gone, "0", state=Running())
        child = client.create_flow_run(plan_batches, parent_task_run_id=task_run.id, state=Running())

        marked = _probe_flow()()

        names = {client.read_flow_run(i).name for i in (gone, child.id)}
        assert names <= set(marked)
        for i in (elsewhere, unrecorded, alive):
            assert client.read_flow_run(i).state.type == StateType.RUNNING
        crashed = client.read_flow_run(gone).state
        assert (
            crashed.type == StateType.CRASHED
            and f"(pid {dead.pid} on host {HOST}) is gone" in crashed.message
        )
        child_state = client.read_flow_run(child.id).state
        assert child_state.type == StateType.CRASHED and "parent" in child_state.message
        assert client.read_task_run(task_run.id).state.type == StateType.CRASHED


@pytest.mark.usefixtures("prefect_api")
def test_an_api_failure_is_a_warning_and_the_flow_goes_on(
    tmp_path: Path, w2m_env: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def broken(*args: object) -> None:
        raise ConnectionError("the API is away")

    monkeypatch.setattr(run_health, "record_process", broken)
    monkeypatch.setattr(run_health, "get_run_logger", lambda: logging.getLogger("test.run_health"))
    inbox = make_inbox(tmp_path / "inbox", {"room-a": 1})
    with caplog.at_level(logging.WARNING, logger="test.run_health"):
        state = ingest(str(inbox), return_state=True)
    assert state.is_completed() and state.result().n_ingested == 1
    warned = [r.getMessage() for r in caplog.records if r.name == "test.run_health"]
    assert warned == [
        "could not check for runs left running by a killed process (ConnectionError: the API is away); going on"
    ]


# ---------------------------------------------------------------- a real w2m killed with SIGKILL


def _runs_of(pid: int) -> dict[str, Any]:
    """The flow runs of our flows recorded by process ``pid`` of this host, by flow name."""
    from prefect.client.schemas.filters import FlowFilter, FlowFilterName
    from prefect.client.schemas.sorting import FlowRunSort

    with _client() as client:
        runs = client.read_flow_runs(
            flow_filter=FlowFilter(name=FlowFilterName(any_=list(run_health.FLOW_NAMES))),
            sort=FlowRunSort.EXPECTED_START_TIME_DESC,
            limit=50,
        )
        flows = {f.id: f.name for f in client.read_flows()}
    records = {r.id: ProcessRecord.from_labels(r.labels) for r in runs}
    mine = [r for r in runs if (rec := records[r.id]) is not None and (rec.host, rec.pid) == (HOST, pid)]
    return {flows[r.flow_id]: r for r in mine}


def _subflows(parent: UUID) -> list[Any]:
    from prefect.client.schemas.filters import FlowRunFilter, FlowRunFilterParentFlowRunId

    with _client() as client:
        return list(
            client.read_flow_runs(
                flow_run_filter=FlowRunFilter(parent_flow_run_id=FlowRunFilterParentFlowRunId(any_=[parent]))
            )
        )


def _open_task_runs(flow_run_ids: list[UUID]) -> list[Any]:
    from prefect.client.schemas.filters import FlowRunFilter, FlowRunFilterId
    from prefect.client.schemas.objects import StateType

    with _client() as client:
        tasks = client.read_task_runs(flow_run_filter=FlowRunFilter(id=FlowRunFilterId(any_=flow_run_ids)))
    return [
        t for t in tasks if t.state is not None and t.state.type in (StateType.RUNNING, StateType.PENDING)
    ]


def _assert_crashed_by(run_id: UUID, pid: int | None, by: str) -> None:
    from prefect.client.schemas.objects import StateType

    with _client() as client:
        state = client.read_flow_run(run_id).state
    assert state is not None and state.type == StateType.CRASHED, state
    assert f"marked crashed by run {by} at start" in (state.message or "")
    if pid is not None:
        assert f"the process that ran it (pid {pid} on host {HOST}) is gone" in (state.message or "")


@pytest.mark.slow
@pytest.mark.usefixtures("prefect_api")
def test_a_nightly_killed_mid_ingest_is_marked_crashed_by_the_next_ingest(
    tmp_path: Path, w2m_env: Path
) -> None:
    from prefect.client.schemas.filters import LogFilter, LogFilterFlowRunId
    from prefect.client.schemas.objects import StateType
    from prefect.logging.handlers import APILogWorker

    inbox = make_inbox(tmp_path / "inbox", {f"room-{k:02d}": 3 for k in range(30)})
    pid = run_w2m_and_kill(["nightly", str(inbox)], w2m_env / "walk2map.db", "walks", 1)
    killed = _runs_of(pid)
    assert set(killed) == {"nightly", "ingest"}, killed
    assert all(r.state.type == StateType.RUNNING for r in killed.values())
    assert _open_task_runs([r.id for r in killed.values()])  # its rooms' tasks were running too

    state = ingest(str(inbox), return_state=True)
    assert state.is_completed() and state.result().n_failed == 0
    new_id = state.state_details.flow_run_id
    assert isinstance(new_id, UUID)
    with _client() as client:
        new = client.read_flow_run(new_id)
    assert new.state is not None and new.state.type == StateType.COMPLETED
    assert ProcessRecord.from_labels(new.labels) == this_process()
    for run in killed.values():
        _assert_crashed_by(run.id, pid, new.name)
    assert not _open_task_runs([r.id for r in killed.values()])

    APILogWorker.drain_all(timeout=30)
    with _client() as client:
        logs = client.read_logs(log_filter=LogFilter(flow_run_id=LogFilterFlowRunId(any_=[new_id])))
    lines = [log.message for log in logs if log.level == 30 and "is gone" in log.message]
    assert len(lines) == 2 and all(f"pid {pid}" in m for m in lines), lines
    assert {r.name for r in killed.values()} == {m.split()[2] for m in lines}


@pytest.mark.slow
@pytest.mark.usefixtures("prefect_api")
def test_a_nightly_killed_mid_reconstruct_is_marked_crashed_with_its_subflows(
    tmp_path: Path, w2m_env: Path
) -> None:
    from prefect.client.schemas.objects import StateType

    inbox = make_inbox(tmp_path / "inbox", {f"room-{k:02d}": 1 for k in range(24)})
    assert ingest(str(inbox)).n_ingested == 24
    db = w2m_env / "walk2map.db"
    pid = run_w2m_and_kill(["nightly", str(inbox), "--batch-size", "2"], db, "floor_plans", 1)
    assert count_rows(db, "floor_plans") < 24, "the kill should land mid-reconstruct"
    killed = _runs_of(pid)
    assert {k: r.state.type for k, r in killed.items()} == {
        "nightly": StateType.RUNNING,
        "ingest": StateType.COMPLETED,
        "reconstruct": StateType.RUNNING,
    }
    batches = [r for r in _subflows(killed["reconstruct"].id) if r.state.type == StateType.RUNNING]
    assert len(batches) == 1  # plan-batches: a subflow without a record of its own

    state = reconstruct(return_state=True)
    assert state.is_completed() and state.result().n_failed == 0
    with _client() as client:
        new = client.read_flow_run(state.state_details.flow_run_id)
    _assert_crashed_by(killed["nightly"].id, pid, new.name)
    _assert_crashed_by(killed["reconstruct"].id, pid, new.name)
    _assert_crashed_by(batches[0].id, None, new.name)
    with _client() as client:
        assert (
            client.read_flow_run(killed["ingest"].id).state.type == StateType.COMPLETED
        )  # finished: left as it was
    assert not _open_task_runs([killed["nightly"].id, killed["reconstruct"].id, batches[0].id])
