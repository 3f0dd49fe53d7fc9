"""Saving floor-plan versions: a plan from the core, in its first walk's frame, stored in the room frame.

Where the plan and its walks lie in the room is the core's to say (:mod:`w2m_core.frames`); this
module stores the result.

Versioning: a new version (1, 2, 3 ...) is written only when the set of walks, the model version or
the parameter hash differs from the current (newest) version's; the same inputs again write nothing.
Each plan (its row, doors, furniture, walk links and grid) is written in one transaction. Concurrent
writers of one room: the room row is locked (``SELECT ... FOR UPDATE``) on PostgreSQL, SQLite write
transactions start with ``BEGIN IMMEDIATE``, and a unique ``(room_id, version)`` with a retry turns any
race left into the next version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from shapely.geometry.base import BaseGeometry
from sqlalchemy import insert, select, update
from sqlalchemy.exc import DBAPIError, IntegrityError
from sqlalchemy.orm import Session

from storage.geo import WGS84_DIGITS, to_geojson_text, to_wkt_text
from storage.records import PlanToSave, SavedPlan
from storage.repository._plan_reads import latest_plan_row
from storage.repository._rooms import find_room
from storage.repository._rows import (
    georef_of,
    grid_row,
    jsonable_extra,
    plan_walk_rows,
    to_room_columns,
    walk_frame_of,
)
from storage.repository._session import RetryIf, Sessions, database_error, is_transient
from storage.schema import FloorPlanRow, PlanDoorRow, PlanFurnitureRow, PlanWalkRow, WalkRow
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


def mean_confidence(plan: Plan) -> float:
    """The plan's mean confidence: the mean over its footprint, door and furniture confidences."""
    confs = (plan.footprint_confidence, *plan.door_confidences, *plan.furniture_confidences)
    return float(np.mean(confs))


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


# ---------------------------------------------------------------------- frames and geometry
# The frame handling of save_plan: the first walk's frame (_anchored_to_room), the plan's geometry
# in the room frame (_plan_rows) and the other walks' frames (_walks_to_room).
@dataclasses.dataclass(frozen=True, slots=True)
class _Geo:
    """Geometry of one feature, ready for its row: room frame, WGS84 (georeferenced rooms) and text."""

    local: BaseGeometry
    wgs84: BaseGeometry | None
    wkt: str
    geojson: str
    lonlat_geojson: str | None

    def columns(self, geom: str = "geom", text: str = "") -> dict[str, Any]:
        """Its row's columns: ``geom`` (room frame), ``{geom}_wgs84`` and ``{text}wkt`` ... (the texts)."""
        return {
            geom: self.local,
            f"{geom}_wgs84": self.wgs84,
            f"{text}wkt": self.wkt,
            f"{text}geojson": self.geojson,
            f"{text}lonlat_geojson": self.lonlat_geojson,
        }


def _geo(g: BaseGeometry, georef: Georeference | None) -> _Geo:
    """The row geometry of ``g`` (room-frame metres), in WGS84 too when the room is georeferenced.

    The texts are in RFC 7946 winding (:mod:`storage.geo`); the geometry columns keep ``g`` as it is.
    """
    w = georef.local_to_wgs84(g) if georef is not None else None
    return _Geo(
        g,
        w,
        to_wkt_text(g),
        to_geojson_text(g),
        None if w is None else to_geojson_text(w, digits=WGS84_DIGITS),
    )


def _length_m(g: BaseGeometry) -> float:
    return float(g.length)


def _area_m2(g: BaseGeometry) -> float:
    return float(g.area)


def _feature_rows(
    plan_id: int,
    kind: str,
    geos: list[_Geo],
    confidences: Sequence[float],
    size_column: str,
    size: Callable[[BaseGeometry], float],
) -> list[dict[str, Any]]:
    """The rows of a plan's doors (``kind="door"``) or furniture pieces (``"furniture"``), in order.

    Each has its ``{kind}_index``, geometry columns (:meth:`_Geo.columns`), ``size_column`` (its
    ``size``: a door's width in metres, a piece's area in square metres) and confidence.
    """
    return [
        {
            "plan_id": plan_id,
            f"{kind}_index": k,
            **g.columns(),
            size_column: size(g.local),
            "confidence": float(c),
        }
        for k, (g, c) in enumerate(zip(geos, confidences, strict=True))
    ]


def _plan_rows(plan: Plan, georef: Georeference | None) -> dict[str, Any]:
    """Everything of a plan's rows that needs no database (computed outside the transaction).

    ``plan`` is in the room frame (:func:`w2m_core.frames.plan_in_frame`); its grid transform is room
    to grid.
    """
    footprint: BaseGeometry = plan.footprint
    doors: list[BaseGeometry] = list(plan.doors)
    furniture: list[BaseGeometry] = list(plan.furniture.geoms)
    fp = _geo(footprint, georef)
    bbox = fp.wgs84.bounds if fp.wgs84 is not None else (None, None, None, None)
    centroid = fp.wgs84.centroid if fp.wgs84 is not None else None
    return {
        "footprint": fp,
        "doors": [_geo(d, georef) for d in doors],
        "furniture": [_geo(p, georef) for p in furniture],
        "bbox": bbox,
        "centroid": None if centroid is None else (centroid.x, centroid.y),
        "room_to_grid": plan.transform,
        "area_m2": float(footprint.area),
        "furniture_area_m2": float(sum(p.area for p in furniture)),
        "mean_confidence": mean_confidence(plan),
        "extra": jsonable_extra(plan.extra),
    }


def _set_walk_frames(s: Session, frames: dict[int, RigidTransform]) -> None:
    """Update the ``to_room`` columns of the walks (walk id -> walk-to-room transform)."""
    for walk_id, t in frames.items():
        s.execute(update(WalkRow).where(WalkRow.id == walk_id).values(**to_room_columns(t)))


# ---------------------------------------------------------------------- the writer
_Job = tuple[str, Plan, list[int], str, str, dict[str, Any], dict[int, RigidTransform]]
"""One plan ready to write: room key, plan, walk ids, parameter and inputs hashes, its rows' values
(:func:`_plan_rows`) and the walks' new frames (the arguments of ``PlanWriter._write_plan``)."""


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
            job = self._prepare(s, room_key, plan, walk_ids, param_hash, walk_frames)
        return self._run_in_transaction(
            lambda s: self._write_plan(s, *job),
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
            for k, job in enumerate(jobs):
                try:
                    prepared = self._prepare(
                        s, job.room_key, job.plan, job.walk_ids, param_hash, job.walk_frames
                    )
                except InvalidInputError as exc:
                    results.append(exc)
                    continue
                results.append(None)
                ready.append((k, prepared))

        def write_all(s: Session) -> list[SavedPlan]:
            return [self._write_plan(s, *prepared) for _, prepared in ready]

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

    def _prepare(
        self,
        s: Session,
        room_key: str,
        plan: Plan,
        walk_ids: Sequence[int],
        param_hash: str,
        walk_frames: Sequence[RigidTransform | None] | None,
    ) -> _Job:
        """What :meth:`_write_plan` needs of one plan, read in the transaction ``s`` and computed."""
        ids = [int(w) for w in walk_ids]
        if not ids or len(set(ids)) != len(ids):
            raise InvalidInputError(f"walk_ids={ids}; give the distinct ids of the walks that went in")
        if len(ids) != plan.n_walks:
            raise InvalidInputError(
                f"the plan says it used {plan.n_walks} walks but {len(ids)} walk ids were given"
            )
        room = find_room(s, room_key)
        georef = georef_of(room)
        h = _inputs_hash(ids, plan.model_version, param_hash, georef)
        found = {
            r.id: r
            for r in s.execute(
                select(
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
                ).where(WalkRow.id.in_(ids))
            ).all()
        }
        missing = [w for w in ids if w not in found or found[w].room_id != room.id]
        if missing:
            raise InvalidInputError(f"walks {missing} are not stored walks of room {room_key!r}")
        placement = place_walks_in_room([walk_frame_of(found[w]) for w in ids], walk_frames, georef)
        prepared = _plan_rows(plan_in_frame(plan, placement.plan_to_room), georef)
        walk_to_room = {w: f for w, f in zip(ids, placement.walk_to_room, strict=True) if f is not None}
        return room_key, plan, ids, param_hash, h, prepared, walk_to_room

    def _write_plan(
        self,
        s: Session,
        room_key: str,
        plan: Plan,
        ids: list[int],
        param_hash: str,
        h: str,
        p: dict[str, Any],
        walk_to_room: dict[int, RigidTransform],
    ) -> SavedPlan:
        """One attempt at the plan's rows, in the write transaction ``s``."""
        room = find_room(s, room_key, lock=self._postgres)
        latest = latest_plan_row(s, room.id)
        _set_walk_frames(s, walk_to_room)
        if latest is not None and latest.inputs_hash == h:
            if room.needs_replan and not latest.has_erased_inputs:
                room.needs_replan = False
            return SavedPlan(room_key, latest.id, latest.version, created=False)
        version = (latest.version if latest is not None else 0) + 1
        fp: _Geo = p["footprint"]
        bbox = p["bbox"]
        centroid = p["centroid"] or (None, None)
        row = FloorPlanRow(
            room_id=room.id,
            version=version,
            model_version=plan.model_version,
            param_hash=param_hash,
            inputs_hash=h,
            n_walks=len(ids),
            has_erased_inputs=False,
            **fp.columns("footprint", text="footprint_"),
            min_lon_deg=bbox[0],
            min_lat_deg=bbox[1],
            max_lon_deg=bbox[2],
            max_lat_deg=bbox[3],
            centroid_lon_deg=centroid[0],
            centroid_lat_deg=centroid[1],
            area_m2=p["area_m2"],
            n_doors=len(plan.doors),
            furniture_area_m2=p["furniture_area_m2"],
            mean_confidence=p["mean_confidence"],
            footprint_confidence=float(plan.footprint_confidence),
            extra=p["extra"],
        )
        s.add(row)
        s.flush()
        doors = _feature_rows(row.id, "door", p["doors"], plan.door_confidences, "width_m", _length_m)
        furniture = _feature_rows(
            row.id, "furniture", p["furniture"], plan.furniture_confidences, "area_m2", _area_m2
        )
        if doors:
            s.execute(insert(PlanDoorRow), doors)
        if furniture:
            s.execute(insert(PlanFurnitureRow), furniture)
        s.execute(insert(PlanWalkRow), plan_walk_rows(row.id, ids, plan.registration))
        grid = grid_row(plan, p["room_to_grid"])
        grid.plan_id = row.id
        s.add(grid)
        room.needs_replan = False
        s.flush()
        return SavedPlan(room_key, row.id, version, created=True)
