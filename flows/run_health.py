"""Runs left RUNNING by a process that is gone are marked ``Crashed`` when one of our flows starts.

A ``w2m nightly`` (or ``ingest``, ``reconstruct``) killed with SIGKILL, or on a machine that lost
power, never reports its end: its Prefect flow run stays RUNNING in the server for good. To notice
it, every run of ``ingest``, ``reconstruct`` and ``nightly`` first records which process runs it,
as three labels of its flow run (:class:`ProcessRecord`: host name, pid, and the process's start as
the kernel counts it, so that a reused pid is not taken for the old process). Then the outermost run
of the process (not a subflow: its parent did it) sweeps: it reads the flow runs of those three
flows that are RUNNING or PENDING (one API read) and sets ``Crashed`` on each whose recorded process
was on this host and is gone (no such pid, a zombie, or a pid now used by a process started at
another time), with a message naming the pid, the host and the run that marked it. The subflow runs
(``plan-batches``) and task runs that such a run left RUNNING or PENDING are marked with it.

Not marked: runs recorded on another host (their processes cannot be seen from here; they are
marked by the next run on their own host), and runs without a record (started by an older
walk2map). Labels are used rather than ``infrastructure_pid``, which a Prefect worker sets to its
own handle of the run (a pid, a container) to cancel it. The process's start is read from
``/proc`` (Linux); elsewhere only the pid is checked (``os.kill(pid, 0)``), so a reused pid looks
alive there and its run is left alone.

Nothing here ever fails a flow: a failure to talk to the API is a warning in the run log.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal
from uuid import UUID

from prefect import get_run_logger
from prefect.context import FlowRunContext

if TYPE_CHECKING:
    from prefect.client.orchestration import SyncPrefectClient
    from prefect.client.schemas.objects import FlowRun

__all__ = [
    "FLOW_NAMES",
    "ProcessRecord",
    "ProcessState",
    "mark_gone_runs",
    "process_start",
    "process_state",
    "record_and_sweep",
    "record_process",
    "this_process",
]

FLOW_NAMES = ("ingest", "reconstruct", "nightly")
"""The flows whose runs record their process and are swept."""

LABEL_HOST = "walk2map.host"
LABEL_PID = "walk2map.pid"
LABEL_STARTED = "walk2map.process-start"

SWEEP_LIMIT = 200
"""Flow runs read per sweep (the Prefect server's default page); more wait for the next start."""

MAX_DEPTH = 4
"""Levels of subflow runs under a run marked crashed that are marked with it (nightly has three)."""

_PROC = Path("/proc")

ProcessState = Literal["alive", "gone", "elsewhere"]


@dataclass(frozen=True, slots=True)
class ProcessRecord:
    """The process that runs a flow run, as its labels record it.

    ``started`` is :func:`process_start` of the process when it was recorded, ``""`` when the
    system could not tell (no ``/proc``).
    """

    host: str
    pid: int
    started: str

    def labels(self) -> dict[str, str]:
        """The flow run labels that record this process."""
        return {LABEL_HOST: self.host, LABEL_PID: str(self.pid), LABEL_STARTED: self.started}

    @classmethod
    def from_labels(cls, labels: Mapping[str, object]) -> ProcessRecord | None:
        """The process recorded in a flow run's labels; None when there is none (or it is garbled)."""
        host, pid, started = (labels.get(k) for k in (LABEL_HOST, LABEL_PID, LABEL_STARTED))
        if not isinstance(host, str) or not host or pid is None:
            return None
        try:
            pid_n = int(str(pid))
        except ValueError:
            return None
        if pid_n <= 0:
            return None
        return cls(host, pid_n, "" if started is None else str(started))

    def describe(self) -> str:
        """``pid N on host H``, as messages name it."""
        return f"pid {self.pid} on host {self.host}"


def _boot_id() -> str:
    try:
        return (_PROC / "sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return ""


def process_start(pid: int) -> str | None:
    """When process ``pid`` started, as an opaque stamp; None when no such live process exists.

    On Linux the stamp is the process's start in clock ticks since boot (``/proc/PID/stat``, field
    22) and the boot's id, so it differs for any other process that later gets the same pid, also
    after a reboot. A zombie (killed, not yet reaped) counts as gone. Without ``/proc`` the stamp is
    ``""`` for any pid that exists (``os.kill(pid, 0)``).
    """
    if pid <= 0:
        return None
    if not (_PROC / "self/stat").exists():
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:  # it exists, under another user
            return ""
        return ""
    try:
        stat = (_PROC / str(pid) / "stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = stat.rpartition(")")[2].split()  # the name in parentheses may hold spaces
    if len(fields) < 20 or fields[0] in ("Z", "X", "x"):
        return None
    return f"{fields[19]}@{_boot_id()}"


def this_process() -> ProcessRecord:
    """The record of the process calling it."""
    pid = os.getpid()
    return ProcessRecord(socket.gethostname(), pid, process_start(pid) or "")


def process_state(record: ProcessRecord, host: str | None = None) -> ProcessState:
    """Whether the recorded process still runs: ``alive``, ``gone``, or ``elsewhere`` (another host).

    ``host`` is this machine's name (default :func:`socket.gethostname`). A pid that exists but was
    started at another time than recorded is a reused pid: the recorded process is ``gone``.
    """
    if record.host != (host or socket.gethostname()):
        return "elsewhere"
    now = process_start(record.pid)
    if now is None:
        return "gone"
    if record.started and now and now != record.started:
        return "gone"
    return "alive"


def record_process(client: SyncPrefectClient, flow_run_id: UUID, record: ProcessRecord) -> None:
    """Record ``record`` as the process of flow run ``flow_run_id`` (its labels; others are kept)."""
    client.update_flow_run_labels(flow_run_id, dict(record.labels()))


def _open_runs(client: SyncPrefectClient, exclude: list[UUID], parents: list[UUID] | None) -> list[FlowRun]:
    """Our flows' RUNNING or PENDING runs (or, with ``parents``, those runs' subflow runs of any flow)."""
    from prefect.client.schemas.filters import (
        FlowFilter,
        FlowFilterName,
        FlowRunFilter,
        FlowRunFilterId,
        FlowRunFilterParentFlowRunId,
        FlowRunFilterState,
        FlowRunFilterStateType,
    )
    from prefect.client.schemas.objects import StateType
    from prefect.client.schemas.sorting import FlowRunSort

    newest = FlowRunSort.EXPECTED_START_TIME_DESC  # runs of older versions (no record) do not crowd them out
    open_states = FlowRunFilterState(type=FlowRunFilterStateType(any_=[StateType.RUNNING, StateType.PENDING]))
    runs = FlowRunFilter(state=open_states, id=FlowRunFilterId(not_any_=exclude))
    if parents is None:
        flows = FlowFilter(name=FlowFilterName(any_=list(FLOW_NAMES)))
        return client.read_flow_runs(flow_filter=flows, flow_run_filter=runs, sort=newest, limit=SWEEP_LIMIT)
    runs.parent_flow_run_id = FlowRunFilterParentFlowRunId(any_=parents)
    return client.read_flow_runs(flow_run_filter=runs, sort=newest, limit=SWEEP_LIMIT)


def _orphaned(child: FlowRun, host: str | None) -> bool:
    """Whether a subflow run of a run whose process is gone is gone too (it ran in that process unless it says otherwise)."""
    rec = ProcessRecord.from_labels(child.labels)
    return rec is None or process_state(rec, host) == "gone"


def _crash_task_runs(client: SyncPrefectClient, flow_run_ids: list[UUID], message: str) -> int:
    """Set Crashed on the RUNNING or PENDING task runs of ``flow_run_ids``; how many."""
    from prefect.client.schemas.filters import (
        FlowRunFilter,
        FlowRunFilterId,
        TaskRunFilter,
        TaskRunFilterState,
        TaskRunFilterStateType,
    )
    from prefect.client.schemas.objects import StateType
    from prefect.states import Crashed

    tasks = client.read_task_runs(
        flow_run_filter=FlowRunFilter(id=FlowRunFilterId(any_=flow_run_ids)),
        task_run_filter=TaskRunFilter(
            state=TaskRunFilterState(type=TaskRunFilterStateType(any_=[StateType.RUNNING, StateType.PENDING]))
        ),
        limit=SWEEP_LIMIT,
    )
    for t in tasks:
        client.set_task_run_state(t.id, Crashed(message=message), force=True)
    return len(tasks)


def mark_gone_runs(client: SyncPrefectClient, current: FlowRun, host: str | None = None) -> tuple[str, ...]:
    """Set Crashed on the runs of :data:`FLOW_NAMES` whose recorded process on this host is gone.

    ``current`` (the run sweeping) is never marked. The subflow runs and task runs left RUNNING or
    PENDING under a marked run are marked too. One line per marked flow run goes to the run log.

    Returns
    -------
    tuple of str
        The names of the flow runs marked, the runs found first, then their subflow runs.
    """
    from prefect.states import Crashed

    logger = get_run_logger()
    by = f"marked crashed by run {current.name} at start"
    gone: list[tuple[FlowRun, str]] = []
    for run in _open_runs(client, [current.id], None):
        rec = ProcessRecord.from_labels(run.labels)
        if rec is not None and process_state(rec, host) == "gone":
            gone.append((run, f"the process that ran it ({rec.describe()}) is gone; {by}"))
    level = [run.id for run, _ in gone]
    seen = [current.id, *level]
    for _ in range(MAX_DEPTH):  # subflows (plan-batches) ran in their parent's process
        if not level:
            break
        children = [c for c in _open_runs(client, seen, level) if _orphaned(c, host)]
        gone += [(c, f"the process of its parent flow run is gone; {by}") for c in children]
        level = [c.id for c in children]
        seen += level
    for run, message in gone:
        client.set_flow_run_state(run.id, Crashed(message=message), force=True)
        was = run.state.name if run.state is not None else "open"
        logger.warning("flow run %s (id %s) was left %s: %s", run.name, run.id, was, message)
    if gone:
        n_tasks = _crash_task_runs(client, [run.id for run, _ in gone], f"its flow run crashed; {by}")
        if n_tasks:
            logger.warning("%d task runs of those flow runs marked crashed too", n_tasks)
    return tuple(run.name for run, _ in gone)


def record_and_sweep() -> tuple[str, ...]:
    """Record this process on the current flow run, then mark the runs whose process is gone.

    Called first thing in the body of each flow of :data:`FLOW_NAMES`. A subflow run only records
    (its parent swept). Outside a flow run it does nothing. Never raises: a failure to reach the
    API is logged as a warning and the flow goes on.

    Returns
    -------
    tuple of str
        The names of the flow runs marked crashed (see :func:`mark_gone_runs`); empty when none,
        for a subflow, or when the API could not be reached.
    """
    ctx = FlowRunContext.get()
    run = ctx.flow_run if ctx is not None else None
    if run is None:
        return ()
    from prefect.client.orchestration import get_client

    logger = get_run_logger()
    try:
        with get_client(sync_client=True) as client:
            record_process(client, run.id, this_process())
            if run.parent_task_run_id is not None:
                return ()
            return mark_gone_runs(client, run)
    except Exception as exc:  # never fail the flow over its bookkeeping
        logger.warning(
            "could not check for runs left running by a killed process (%s: %s); going on",
            type(exc).__name__,
            exc,
        )
        return ()
