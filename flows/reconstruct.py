"""The ``reconstruct`` flow: a new plan version for every room whose evidence changed.

The rooms come from :meth:`storage.repository.Repository.rooms_to_replan` (new walks, erased walks,
another model version or other parameters), so the work grows with the rooms that changed, not with
all rooms. They are planned in batches of ``batch_size`` rooms (one cascade forward pass per batch,
each room's walks fused). By default the batches are dealt into lanes, one task per thread of this
process; a lane's task reads and stores its batches in turn, and their networks run on worker
processes as in ``w2m plan-many`` (``pool="auto"``: from two batches on; ``pool="threads"`` plans on
the threads themselves). ``executor="dask"`` runs each batch as a task on Dask instead: a local
cluster of ``n_workers`` processes, or the scheduler at ``W2M_DASK_ADDRESS``. A batch's plans
are written in one transaction (:meth:`~storage.repository.Repository.save_plans`), so a batch killed
half-way leaves whole batches only and the next run completes the rest.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from prefect import flow, get_run_logger, task
from prefect.task_runners import ThreadPoolTaskRunner

from flows.batches import DEFAULT_WORKERS, network_threads
from flows.common import call_retrying, lanes, repository, retrying_task, settings_for
from flows.methods import select_method
from flows.planning import choose_pool, plan_all, plan_all_in_worker, planning_pool, warm_planning_pool
from flows.reports import log_reconstruct, publish_summary, reconstruct_lines
from flows.run_health import record_and_sweep
from storage.extras import import_extra
from storage.inbox import clean_text
from storage.model_files import DEFAULT_MODEL_DIR, cascade_version
from storage.records import PlanToSave, StoredWalk
from storage.repository import Repository, hash_params
from storage.settings import StorageSettings
from w2m_core.cascade_params import CascadeParams
from w2m_core.errors import W2MError
from w2m_core.frames import registered_to_first
from w2m_core.fusion import GEO_TOLERANCE_M, MIN_MARGIN, NORTH_UP_TOLERANCE_DEG
from w2m_core.grid import walk_fit_problem
from w2m_core.params import GridParams

log = logging.getLogger(__name__)

Executor = Literal["threads", "processes", "dask"]
"""Where the batches' tasks run: threads of this process, or Dask. ``"processes"`` is the threads
executor with ``pool="processes"``."""
PoolChoice = Literal["auto", "threads", "processes"]
"""Where the threads executor plans (:func:`flows.planning.choose_pool`)."""
DASK_ADDRESS_ENV = "W2M_DASK_ADDRESS"
FUSION_RULE = "register-max-v3"
"""Names the rule that fuses a room's walks (:func:`w2m_core.fusion.fuse_walks`: registration to the
first walk, narrowed by north-up frames and geo anchors; ambiguous walks not fused; the pixel-wise
maximum of the maps); part of the parameter hash, so a new rule re-plans every room. Its history:
docs/benchmarks.md."""


def run_params() -> dict[str, Any]:
    """Everything besides the model and the walks that decides a plan (hashed into ``param_hash``)."""
    return {
        "grid": asdict(GridParams()),
        "cascade": asdict(CascadeParams()),
        "fusion": FUSION_RULE,
        "fusion_min_margin": MIN_MARGIN,
        "fusion_north_up_tolerance_deg": NORTH_UP_TOLERANCE_DEG,
        "fusion_geo_tolerance_m": GEO_TOLERANCE_M,
    }


PARAM_HASH = hash_params(run_params())


def model_version(model_dir: str | None = None) -> str:
    """The version string of the models in ``model_dir`` (default: the shipped ones).

    Their files are checked against the card, as on loading, but the networks are not loaded: a
    run that plans on worker processes never imports torch here
    (:func:`storage.model_files.cascade_version`).
    """
    return cascade_version(Path(model_dir or DEFAULT_MODEL_DIR))


@dataclass(frozen=True, slots=True)
class RoomResult:
    """What became of one room.

    ``planned`` (a new version), ``unchanged``, ``rejected`` (its walks cannot make a plan, for example
    they do not fit one grid) or ``failed`` (the run could not finish it; the next run retries).
    ``quarantined``: the walks of the room that cannot be planned on their own (a walk larger than the
    grid, say with one far outlying sample), as ``"recording N (walk W)"`` to why; their recordings
    were quarantined, and the room was planned from its other walks.
    """

    room_key: str
    outcome: Literal["planned", "unchanged", "rejected", "failed"]
    version: int | None = None
    n_walks: int = 0
    error: str | None = None
    quarantined: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True, slots=True)
class ReconstructSummary:
    """One reconstruct run."""

    n_rooms: int
    n_planned: int
    n_unchanged: int
    n_rejected: int
    n_failed: int
    executor: str
    seconds: float
    versions: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, str] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)
    quarantined: dict[str, str] = field(default_factory=dict)
    """Walks that cannot be planned on their own, as ``"ROOM: recording N (walk W)"`` to why; their
    recordings are quarantined (``w2m requeue`` sends them back)."""

    def as_dict(self) -> dict[str, Any]:
        """A JSON-able copy."""
        return asdict(self)


def _why(exc: W2MError) -> str:
    return f"{type(exc).__name__}: {exc}"


def plan_rooms(
    room_keys: list[str], settings: StorageSettings, model_dir: str, planners: int = 0
) -> list[RoomResult]:
    """Fuse each room's walks, run the cascade on the batch, store one new version per room.

    ``planners`` > 0: the planning itself runs on a pool of that many worker processes
    (:func:`flows.planning.planning_pool`); the database reads and writes stay here.
    """
    repo = repository(settings)
    stored = repo.walks_of_rooms(room_keys)
    left_out: dict[str, tuple[tuple[str, str], ...]] = {}
    results: list[RoomResult] = []
    for key in room_keys:
        stored[key], left_out[key] = _quarantine_unfit(repo, stored[key])
        if not stored[key] and left_out[key]:  # every walk of the room was unfit
            results.append(RoomResult(key, "rejected", error=left_out[key][0][1], quarantined=left_out[key]))
    keys = [k for k in room_keys if stored[k]]
    results += [RoomResult(k, "unchanged") for k in room_keys if not stored[k] and not left_out[k]]
    walks_of = [[w.framed for w in stored[k]] for k in keys]
    if planners:  # planned in a worker process, stored here
        plans = planning_pool("cascade", model_dir, planners).submit(plan_all_in_worker, walks_of).result()
    else:
        plans = plan_all(*select_method("cascade", Path(model_dir)), walks_of)  # loaded once per process
    jobs: list[PlanToSave] = []
    for key, plan in zip(keys, plans, strict=True):
        walks = stored[key]
        if isinstance(plan, W2MError):  # this room's walks make no plan; the batch goes on
            results.append(RoomResult(key, "rejected", n_walks=len(walks), error=_why(plan)))
            continue
        try:
            # a walk the plan did not fuse keeps its stored frame: its registered pose is a guess
            frames = registered_to_first(plan, [w.walk for w in walks])
        except W2MError as exc:
            results.append(RoomResult(key, "rejected", n_walks=len(walks), error=_why(exc)))
            continue
        jobs.append(PlanToSave(key, plan, [w.walk_id for w in walks], frames))
    # the batch's plans in one transaction: all of them or, interrupted, none
    for job, saved in zip(jobs, repo.save_plans(jobs, param_hash=PARAM_HASH), strict=True):
        n = len(stored[job.room_key])
        if isinstance(saved, W2MError):
            results.append(RoomResult(job.room_key, "rejected", n_walks=n, error=_why(saved)))
        elif saved.created:
            results.append(RoomResult(job.room_key, "planned", saved.version, n))
        else:
            results.append(RoomResult(job.room_key, "unchanged", saved.version, n))
    return [replace(r, quarantined=left_out.get(r.room_key, ())) for r in results]


@task(name="plan-rooms", task_run_name="plan {batches[0][0]} (+{n_more} rooms)")
def plan_lane(
    batches: list[list[str]], settings: StorageSettings, model_dir: str, n_more: int = 0, planners: int = 0
) -> list[RoomResult]:
    """:func:`plan_rooms` of each batch in turn; a batch that fails is reported, and the next goes on.

    A transient failure (the database busy or away) is retried as a task is
    (:func:`flows.common.call_retrying`); a batch that still fails, or fails on its data, gives
    ``failed`` results for its rooms. Its rooms are then not stored (one transaction per batch), and
    the next run plans them. The batches stored before it stay.
    """
    out: list[RoomResult] = []
    for batch in batches:
        try:
            out += call_retrying(
                functools.partial(plan_rooms, batch, settings, model_dir, planners),
                f"plan {batch[0]} (+{len(batch) - 1})",
            )
        except Exception as exc:
            out += [RoomResult(k, "failed", error=f"{type(exc).__name__}: {exc}") for k in batch]
    return out


def _quarantine_unfit(
    repo: Repository, walks: list[StoredWalk]
) -> tuple[list[StoredWalk], tuple[tuple[str, str], ...]]:
    """The walks that fit the grid, and the others (their recordings quarantined, with why)."""
    fit: list[StoredWalk] = []
    unfit: list[tuple[str, str]] = []
    for w in walks:
        why = walk_fit_problem(w.walk)
        if why is None:
            fit.append(w)
            continue
        reason = clean_text(f"WalkTooLargeError: {why}")
        repo.quarantine_recording(w.recording_id, reason)
        unfit.append((f"recording {w.recording_id} (walk {w.walk_index})", reason))
    return fit, tuple(unfit)


def _mode_name(mode: str, n_workers: int) -> str:
    """How a run planned, as its summary says it."""
    if mode == "processes":
        return f"threads, planning on {n_workers} processes"
    if mode == "dask" and os.environ.get(DASK_ADDRESS_ENV):
        return "dask (remote)"
    return mode


@retrying_task("find-changed-rooms")
def find_changed_rooms(settings: StorageSettings, version: str) -> list[str]:
    """The rooms whose evidence changed since their current plan (see the module docstring)."""
    return repository(settings).rooms_to_replan(version, PARAM_HASH)


def _task_runner(mode: Executor, n_workers: int) -> Any:
    """The task runner of ``mode``: threads planning here, threads feeding planning workers, or Dask."""
    if mode == "threads":
        return ThreadPoolTaskRunner(max_workers=max(1, n_workers))
    if mode == "processes":
        # two lanes per planning worker: while one lane's task reads or stores a batch here, the
        # worker plans the other's, instead of waiting
        return ThreadPoolTaskRunner(max_workers=2 * max(1, n_workers))
    DaskTaskRunner = import_extra("prefect_dask.task_runners", "dask").DaskTaskRunner

    address = os.environ.get(DASK_ADDRESS_ENV)
    if address:
        return DaskTaskRunner(address=address)
    # one worker process per core, one thread each (torch included: no oversubscription), no dashboard port
    return DaskTaskRunner(
        cluster_kwargs={
            "n_workers": n_workers,
            "threads_per_worker": 1,
            "processes": True,
            "dashboard_address": ":0",
            "env": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"},
        }
    )


@flow(name="plan-batches")
def plan_batches(
    batches: list[list[str]], settings: StorageSettings, model_dir: str, planners: int = 0, n_lanes: int = 0
) -> list[RoomResult]:
    """Run :func:`plan_lane` on every lane of batches on this flow's task runner.

    ``n_lanes`` > 0: the batches are dealt into that many lanes (:func:`lanes`), one task each, so
    that a run of many batches makes a few task runs, not one per batch (each costs the Prefect
    server tens of milliseconds: docs/benchmarks.md, throughput, sixth pass); 0: one task per batch.
    A lane whose task fails (its process or thread, not one of its batches) is reported room by room.
    """
    dealt = lanes(batches, n_lanes) if n_lanes > 0 else [[b] for b in batches]
    futures = [plan_lane.submit(d, settings, model_dir, sum(map(len, d)) - 1, planners) for d in dealt]
    out: list[RoomResult] = []
    for lane, fut in zip(dealt, futures, strict=True):
        fut.wait()
        if fut.state.is_completed():
            out.extend(fut.result())
        else:
            exc = fut.state.result(raise_on_failure=False)
            out.extend(RoomResult(k, "failed", error=f"{type(exc).__name__}: {exc}") for b in lane for k in b)
    return out


@flow(name="reconstruct")
def reconstruct(
    database_url: str | None = None,
    blob_root: str | None = None,
    batch_size: int = 16,
    executor: Executor = "threads",
    n_workers: int = DEFAULT_WORKERS,
    model_dir: str | None = None,
    rooms: list[str] | None = None,
    pool: PoolChoice = "auto",
) -> ReconstructSummary:
    """Plan every room whose evidence changed (or only ``rooms``, when given).

    On threads (the default executor), ``pool`` says where the networks run:
    ``"processes"``, the batches dealt into ``2 * n_workers`` lanes, one task each on a thread here,
    which reads and stores them, their planning on ``n_workers`` worker processes (:func:`flows.planning.planning_pool`,
    kept for the process's next run); ``"threads"``, on ``n_workers`` lanes' threads here, the cores shared
    among their networks (:func:`flows.batches.network_threads`); ``"auto"``, processes from two
    batches and two workers on (:func:`flows.planning.choose_pool`). ``executor="processes"`` is
    threads with ``pool="processes"``. ``executor="dask"`` runs the batches on Dask: a local cluster
    of ``n_workers`` processes, or the scheduler named by ``W2M_DASK_ADDRESS``; the database must
    then be reachable from every worker (PostgreSQL), and so must the model folder.
    """
    record_and_sweep()  # runs left RUNNING by a killed process: Crashed
    t0 = time.perf_counter()
    if batch_size < 1 or n_workers < 1:
        raise ValueError(f"batch_size={batch_size}, n_workers={n_workers}; both must be at least 1")
    if executor not in ("threads", "processes", "dask"):
        raise ValueError(f"executor={executor!r}; use threads, processes or dask")
    choose_pool(pool, n_workers, 0)  # a bad choice is said before any work
    if executor == "dask":  # a missing extra is said before any work, not when work first appears
        import_extra("prefect_dask.task_runners", "dask")
    settings = settings_for(database_url, blob_root)
    mdir = model_dir or str(DEFAULT_MODEL_DIR)
    if executor == "processes":
        executor, pool = "threads", "processes"
    if executor == "threads" and pool == "processes":  # the workers load their models while we query
        warm_planning_pool("cascade", mdir, n_workers)
    version = model_version(mdir)
    todo = find_changed_rooms(settings, version)
    if rooms is not None:
        wanted = set(rooms)
        todo = [k for k in todo if k in wanted]
    batches = [todo[k : k + batch_size] for k in range(0, len(todo), batch_size)]
    get_run_logger().info(
        "%d rooms with changed evidence, in %d batches of up to %d (model %s)",
        len(todo),
        len(batches),
        batch_size,
        version,
    )
    results: list[RoomResult] = []
    mode: Executor = "dask" if executor == "dask" else choose_pool(pool, n_workers, len(batches))
    if batches:
        if mode == "processes" and pool == "auto":  # every worker starts now, not at its first batch
            warm_planning_pool("cascade", mdir, n_workers)
        runner = _task_runner(mode, n_workers)
        # on threads the batches' networks share this process's cores
        shared = network_threads(n_workers) if mode == "threads" else contextlib.nullcontext()
        planners = n_workers if mode == "processes" else 0
        # on threads, one lane of batches per task thread; on Dask, one task per batch
        n_lanes = {"threads": n_workers, "processes": 2 * n_workers}.get(mode, 0)
        with shared:
            results = plan_batches.with_options(task_runner=runner)(
                batches, settings, mdir, planners, n_lanes
            )
    summary = ReconstructSummary(
        n_rooms=len(todo),
        n_planned=sum(r.outcome == "planned" for r in results),
        n_unchanged=sum(r.outcome == "unchanged" for r in results),
        n_rejected=sum(r.outcome == "rejected" for r in results),
        n_failed=sum(r.outcome == "failed" for r in results),
        executor=_mode_name(mode, n_workers),
        seconds=time.perf_counter() - t0,
        versions={r.room_key: r.version for r in results if r.outcome == "planned" and r.version is not None},
        rejected={r.room_key: r.error or "" for r in results if r.outcome == "rejected"},
        failed={r.room_key: r.error or "" for r in results if r.outcome == "failed"},
        quarantined={f"{r.room_key}: {what}": why for r in results for what, why in r.quarantined},
    )
    log_reconstruct(summary)
    publish_summary("reconstruct-summary", "walk2map reconstruct run", reconstruct_lines(summary))
    return summary
