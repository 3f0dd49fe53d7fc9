"""Saving floor-plan versions: a plan from the core, in its first walk's frame, stored in the room frame.

Where the plan and its walks lie in the room is the core's to say (:mod:`w2m_core.frames`); this
module stores the result.

Versioning: a new version (1, 2, 3 ...) is written only when the set of walks, the model version or
the parameter hash differs from the current (newest) version's; the same inputs again write nothing.
Each plan (its row, doors, furniture, walk links and grid) is written in one transaction; a batch of
plans (``save_plans``) in one transaction and one statement per table for all of them. Concurrent
writers of one room: the room row is locked (``SELECT ... FOR UPDATE``) on PostgreSQL, SQLite write
transactions start with ``BEGIN IMMEDIATE``, and a unique ``(room_id, version)`` with a retry turns any
race left into the next version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
from collections.abc import Sequence
from typing import Any

from sqlalchemy import func, insert, select, update
from sqlalchemy.exc import DBAPIError, IntegrityError
from sqlalchemy.orm import Session

from storage.records import PlanToSave, SavedPlan
from storage.repository._plan_values import (
    area_m2,
    feature_rows,
    length_m,
    mean_confidence,
    plan_row,
    plan_values,
)
from storage.repository._rooms import find_room
from storage.repository._rows import (
    georef_of,
    grid_row,
    plan_walk_rows,
    to_room_columns,
    walk_frame_of,
)
from storage.repository._session import RetryIf, Sessions, database_error, is_transient
from storage.schema import (
    ConfidenceGridRow,
    FloorPlanRow,
    PlanDoorRow,
    PlanFurnitureRow,
    PlanWalkRow,
    RoomRow,
    WalkRow,
)
from w2m_core.errors import InvalidInputError, StorageError
from w2m_core.frames import place_walks_in_room, plan_in_frame
from w2m_core.geo import Georeference
from w2m_core.types import Plan, RigidTransform

__all__ = ["PlanWriter", "hash_params", "mean_confidence"]

log = logging.getLogger(__name__)


def hash_params(params: Any) -> str:
    """A stable sha256 of run parameters (a dataclass, a pydantic model, a dict or ``None``).

    >>> hash_params({"b": 1, "a": 2}) == hash_params({"a": 2, "b": 1})
    True
    """
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        obj: Any = dataclasses.asdict(params)
    elif hasattr(params, "model_dump"):
        obj = params.model_dump(mode="json")
    else:
        obj = params
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _inputs_hash(
    walk_ids: Sequence[int], model_version: str, param_hash: str, georef: Georeference | None = None
) -> str:
    """The sha256 of a plan's inputs: its walks, model version, parameters and the room's anchor.

    The anchor counts for a georeferenced room only: a new one gives the same plan new WGS84 geometry.
    """
    inputs: dict[str, Any] = {"walks": sorted(walk_ids), "model": model_version, "params": param_hash}
    if georef is not None:  # rooms in a local frame keep the hashes they always had
        inputs["georef"] = [georef.anchor_lon_deg, georef.anchor_lat_deg, georef.heading_deg]
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode("utf-8")).hexdigest()


def _is_version_clash(exc: IntegrityError) -> bool:
    """Whether ``exc`` is another writer's plan taking the same ``(room_id, version)``."""
    msg = str(exc.orig)
    return "uq_floor_plans_room_id_version" in msg or "floor_plans.room_id, floor_plans.version" in msg


def _retry_plan_race(room_key: str) -> RetryIf:
    """The policy of a plan write: a version clash or a transient failure is retried, at every attempt."""

    def retry_if(exc: DBAPIError, attempt: int, last: bool) -> bool:
        if isinstance(exc, IntegrityError):
            if not _is_version_clash(exc):
                raise StorageError(f"cannot store the plan of room {room_key!r}: {exc.orig}") from exc
            log.debug("plan write of %s lost a race (attempt %d); retrying", room_key, attempt)
        elif not is_transient(exc):
            raise database_error(exc) from exc
        else:
            log.debug("plan write of %s hit %s (attempt %d); retrying", room_key, exc.orig, attempt)
        return True

    return retry_if


# ---------------------------------------------------------------------- the writer
_Job = tuple[str, Plan, list[int], str, str, dict[str, Any], dict[int, RigidTransform]]
"""One plan ready to write: room key, plan, walk ids, parameter and inputs hashes, its rows' values
(:func:`plan_values`) and the walks' new frames (what :func:`write_plans` writes)."""


class PlanWriter(Sessions):
    """:meth:`save_plan`: the next version of a room's plan, unless its inputs did not change."""

    def save_plan(
        self,
        room_key: str,
        plan: Plan,
        *,
        walk_ids: Sequence[int],
        param_hash: str,
        walk_frames: Sequence[RigidTransform | None] | None = None,
    ) -> SavedPlan:
        """Store ``plan`` as the room's next version, unless the current version has the same inputs.

        Parameters
        ----------
        room_key : the room.
        plan : the core's plan, in the frame of the walk ``walk_ids[0]``.
        walk_ids : the stored walks that went in (first: the plan's frame); ``len == plan.n_walks``.
        param_hash : :func:`hash_params` of the run parameters.
        walk_frames : optionally, each walk's frame to the first walk's frame as the plan registered
            them (:func:`w2m_core.frames.registered_to_first`); the walks' ``to_room`` transforms are
            updated from them in the same transaction, so a stored walk can be drawn in its room. A
            ``None`` leaves that walk's ``to_room`` as it was (a walk the plan did not fuse, whose
            pose is only a guess). In a georeferenced room, a first walk that carries a geo anchor (a
            lon/lat trajectory) is placed in the room frame by it, and its ``to_room`` updated. The
            frames are composed by the core (:func:`w2m_core.frames.place_walks_in_room`), and the plan
            is stored moved into the room frame (:func:`w2m_core.frames.plan_in_frame`), with its
            walks' registration (``plan.registration``) in typed columns.

        Returns
        -------
        SavedPlan
            ``created=False`` (and the current version) when nothing changed.

        Raises
        ------
        InvalidInputError
            Unknown room, walks not of this room, or ``walk_ids`` not matching ``plan.n_walks``.
        StorageError
            The database failed, or the write lost its race ``max_retries`` times.
        """
        with self._read() as s:
            found = _prepare_all(s, [PlanToSave(room_key, plan, list(walk_ids), walk_frames)], param_hash)[0]
        if isinstance(found, InvalidInputError):
            raise found
        job = found
        return self._run_in_transaction(
            lambda s: write_plans(s, [job], self._postgres)[0],
            retry_if=_retry_plan_race(room_key),
            gave_up=(
                f"could not store the plan of room {room_key!r} after {self.max_retries} attempts "
                "(other writers kept winning); try again"
            ),
            backoff=True,
        )

    def save_plans(
        self, jobs: Sequence[PlanToSave], *, param_hash: str
    ) -> list[SavedPlan | InvalidInputError]:
        """:meth:`save_plan` of many rooms: read in one transaction, written in one transaction.

        A job whose inputs are wrong (unknown room, walks not of the room, ``walk_ids`` not matching
        the plan) gets its :class:`~w2m_core.errors.InvalidInputError` in its place in the result and
        is not written; the others are written together, so an interrupted call leaves all of their
        plans or none. A race with another writer retries the whole write. A room that vanishes
        between the read and the write (erased meanwhile) fails the whole write with its
        ``InvalidInputError``; call again.

        Returns
        -------
        Per job, in order, its :class:`SavedPlan` or the error that kept it out.

        Raises
        ------
        StorageError
            The database failed, or the write lost its race ``max_retries`` times.
        """
        results: list[SavedPlan | InvalidInputError | None] = []
        ready: list[tuple[int, _Job]] = []
        with self._read() as s:
            for k, prepared in enumerate(_prepare_all(s, jobs, param_hash) if jobs else []):
                if isinstance(prepared, InvalidInputError):
                    results.append(prepared)
                    continue
                results.append(None)
                ready.append((k, prepared))

        def write_all(s: Session) -> list[SavedPlan]:
            return write_plans(s, [prepared for _, prepared in ready], self._postgres)

        if ready:
            keys = ", ".join(jobs[k].room_key for k, _ in ready[:3])
            saved = self._run_in_transaction(
                write_all,
                retry_if=_retry_plan_race(keys),
                gave_up=(
                    f"could not store the plans of rooms {keys}... after {self.max_retries} attempts "
                    "(other writers kept winning); try again"
                ),
                backoff=True,
            )
            for (k, _), done in zip(ready, saved, strict=True):
                results[k] = done
        return [r for r in results if r is not None]


_WALK_FRAME_COLUMNS = (
    WalkRow.id,
    WalkRow.room_id,
    WalkRow.north_up,
    WalkRow.anchor_lon_deg,
    WalkRow.anchor_lat_deg,
    WalkRow.to_room_rotation_rad,
    WalkRow.to_room_pivot_walk_x_m,
    WalkRow.to_room_pivot_walk_y_m,
    WalkRow.to_room_pivot_room_x_m,
    WalkRow.to_room_pivot_room_y_m,
)


def _prepare_all(s: Session, jobs: Sequence[PlanToSave], param_hash: str) -> list[_Job | InvalidInputError]:
    """What :func:`write_plans` needs of each plan (or why it cannot be stored), read in ``s``.

    The rooms and the walks of all the jobs are read in one query each; the rest is computed.
    """
    rooms = {
        r.room_key: r
        for r in s.scalars(select(RoomRow).where(RoomRow.room_key.in_({j.room_key for j in jobs})))
    }
    all_ids = {int(w) for j in jobs for w in j.walk_ids}
    found = {r.id: r for r in s.execute(select(*_WALK_FRAME_COLUMNS).where(WalkRow.id.in_(all_ids)))}
    out: list[_Job | InvalidInputError] = []
    for job in jobs:
        try:
            out.append(_prepare(s, rooms.get(job.room_key), found, job, param_hash))
        except InvalidInputError as exc:
            out.append(exc)
    return out


def _prepare(
    s: Session, room: RoomRow | None, found: dict[int, Any], job: PlanToSave, param_hash: str
) -> _Job:
    """What :func:`write_plans` needs of one plan, from its room's row and the walk rows ``found``."""
    room_key, plan = job.room_key, job.plan
    ids = [int(w) for w in job.walk_ids]
    if not ids or len(set(ids)) != len(ids):
        raise InvalidInputError(f"walk_ids={ids}; give the distinct ids of the walks that went in")
    if len(ids) != plan.n_walks:
        raise InvalidInputError(
            f"the plan says it used {plan.n_walks} walks but {len(ids)} walk ids were given"
        )
    if room is None:
        room = find_room(s, room_key)  # raises the error that names the room
    georef = georef_of(room)
    h = _inputs_hash(ids, plan.model_version, param_hash, georef)
    missing = [w for w in ids if w not in found or found[w].room_id != room.id]
    if missing:
        raise InvalidInputError(f"walks {missing} are not stored walks of room {room_key!r}")
    placement = place_walks_in_room([walk_frame_of(found[w]) for w in ids], job.walk_frames, georef)
    prepared = plan_values(plan_in_frame(plan, placement.plan_to_room), georef)
    walk_to_room = {w: f for w, f in zip(ids, placement.walk_to_room, strict=True) if f is not None}
    return room_key, plan, ids, param_hash, h, prepared, walk_to_room


# ---------------------------------------------------------------------- the write
def _distinct_rooms(jobs: Sequence[_Job]) -> list[list[_Job]]:
    """The jobs in order, cut into runs in which no room comes twice (each run written at once)."""
    runs: list[list[_Job]] = []
    seen: set[str] = set()
    for job in jobs:
        if not runs or job[0] in seen:
            runs.append([])
            seen = set()
        runs[-1].append(job)
        seen.add(job[0])
    return runs


def _latest_plans(s: Session, room_ids: Sequence[int]) -> dict[int, Any]:
    """Per room id, its newest plan version's ``id``, ``version``, ``inputs_hash``, ``has_erased_inputs``."""
    newest = (
        select(FloorPlanRow.room_id, func.max(FloorPlanRow.version).label("version"))
        .where(FloorPlanRow.room_id.in_(room_ids))
        .group_by(FloorPlanRow.room_id)
        .subquery()
    )
    q = select(
        FloorPlanRow.room_id,
        FloorPlanRow.id,
        FloorPlanRow.version,
        FloorPlanRow.inputs_hash,
        FloorPlanRow.has_erased_inputs,
    ).join(newest, (FloorPlanRow.room_id == newest.c.room_id) & (FloorPlanRow.version == newest.c.version))
    return {r.room_id: r for r in s.execute(q)}


def write_plans(s: Session, jobs: Sequence[_Job], lock: bool) -> list[SavedPlan]:
    """One attempt at the rows of the plans ``jobs``, in the write transaction ``s``.

    A plan whose inputs hash equals its room's current version's writes nothing (``created=False``);
    the others become their rooms' next versions. Rooms are read (``lock``: ``FOR UPDATE``, in id
    order) and rows inserted a statement per table for all the plans of distinct rooms at once; a room
    that comes twice is written after the first. Raises :class:`InvalidInputError` for a room not in
    the database.
    """
    out: list[SavedPlan] = []
    for run in _distinct_rooms(jobs):
        out += _write_run(s, run, lock)
    return out


def _write_run(s: Session, jobs: Sequence[_Job], lock: bool) -> list[SavedPlan]:
    keys = [j[0] for j in jobs]
    q = select(RoomRow).where(RoomRow.room_key.in_(keys)).order_by(RoomRow.id)
    rooms = {r.room_key: r for r in s.scalars(q.with_for_update() if lock else q)}
    for key in keys:
        if key not in rooms:
            find_room(s, key)  # raises the error that names the room
    latest = _latest_plans(s, [r.id for r in rooms.values()])
    frames = {w: t for job in jobs for w, t in job[6].items()}
    if frames:
        s.execute(update(WalkRow), [{"id": w, **to_room_columns(t)} for w, t in frames.items()])
    out: list[SavedPlan | None] = []
    new: list[tuple[int, int, _Job]] = []  # (its place in out, version, job) of each new version
    rows: list[dict[str, Any]] = []
    for job in jobs:
        room_key, plan, ids, param_hash, h, p, _ = job
        room = rooms[room_key]
        current = latest.get(room.id)
        if current is not None and current.inputs_hash == h:
            if room.needs_replan and not current.has_erased_inputs:
                room.needs_replan = False
            out.append(SavedPlan(room_key, current.id, current.version, created=False))
            continue
        version = (current.version if current is not None else 0) + 1
        new.append((len(out), version, job))
        out.append(None)
        rows.append(plan_row(room.id, version, plan, ids, param_hash, h, p))
        room.needs_replan = False
    if rows:
        plan_ids = list(
            s.scalars(insert(FloorPlanRow).returning(FloorPlanRow.id, sort_by_parameter_order=True), rows)
        )
        doors: list[dict[str, Any]] = []
        furniture: list[dict[str, Any]] = []
        walks: list[dict[str, Any]] = []
        for plan_id, (_, _, (_, plan, ids, _, _, p, _)) in zip(plan_ids, new, strict=True):
            doors += feature_rows(plan_id, "door", p["doors"], plan.door_confidences, "width_m", length_m)
            furniture += feature_rows(
                plan_id, "furniture", p["furniture"], plan.furniture_confidences, "area_m2", area_m2
            )
            walks += plan_walk_rows(plan_id, ids, plan.registration)
        for table, values in ((PlanDoorRow, doors), (PlanFurnitureRow, furniture), (PlanWalkRow, walks)):
            if values:
                s.execute(insert(table), values)
        grids = []
        for plan_id, (slot, version, (room_key, plan, _, _, _, p, _)) in zip(plan_ids, new, strict=True):
            grids.append(grid_row(plan_id, plan, p["room_to_grid"]))
            out[slot] = SavedPlan(room_key, plan_id, version, created=True)
        s.execute(insert(ConfidenceGridRow), grids)
    s.flush()
    return [o for o in out if o is not None]
