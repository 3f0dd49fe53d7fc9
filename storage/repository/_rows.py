"""Conversions between the ORM rows of :mod:`storage.schema` and the records the repository returns."""

from __future__ import annotations

import dataclasses
import json
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import numpy as np
from shapely.geometry import LineString, MultiPolygon, Polygon

from storage.records import (
    PlanSummary,
    RecordingInfo,
    RecordingStatus,
    RoomInfo,
    StoredPlan,
    StoredWalk,
)
from storage.schema import (
    ConfidenceGridRow,
    FloorPlanRow,
    PlanDoorRow,
    PlanFurnitureRow,
    PlanWalkRow,
    RecordingRow,
    RoomRow,
    WalkRow,
)
from w2m_core.errors import StorageError
from w2m_core.geo import Georeference
from w2m_core.types import (
    CellConfidence,
    FloorPlanGrid,
    GeoAnchor,
    Plan,
    RigidTransform,
    RoomRegistration,
    Walk,
    WalkFrame,
)

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = [
    "georef_of",
    "grid_row",
    "jsonable_extra",
    "plan_summary",
    "plan_walk_rows",
    "recording_info",
    "registration_of",
    "room_info",
    "stored_plan",
    "stored_walk",
    "to_room_columns",
    "to_room_of",
    "walk_columns",
    "walk_frame_of",
    "walk_row",
]

_R = TypeVar("_R", bound="DataclassInstance")


class _ToRoomColumns(Protocol):
    """A walk row, or a row of its ``to_room_*`` columns."""

    @property
    def to_room_rotation_rad(self) -> float: ...
    @property
    def to_room_pivot_walk_x_m(self) -> float: ...
    @property
    def to_room_pivot_walk_y_m(self) -> float: ...
    @property
    def to_room_pivot_room_x_m(self) -> float: ...
    @property
    def to_room_pivot_room_y_m(self) -> float: ...


class _FrameColumns(_ToRoomColumns, Protocol):
    """A walk row, or a row of its frame columns (``north_up``, the anchor, ``to_room_*``)."""

    @property
    def north_up(self) -> bool: ...
    @property
    def anchor_lon_deg(self) -> float | None: ...
    @property
    def anchor_lat_deg(self) -> float | None: ...


def jsonable_extra(extra: dict[str, Any]) -> dict[str, Any]:
    """The JSON-serialisable items of ``extra`` (arrays as lists, numpy scalars as numbers), keys as text."""
    out: dict[str, Any] = {}
    for k, v in extra.items():
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        try:
            json.dumps(v, allow_nan=False)
        except (TypeError, ValueError):
            continue
        out[str(k)] = v
    return out


def _record(record: type[_R], row: object, **given: Any) -> _R:
    """A ``record`` of ``row``: the fields ``given``, the others the row's attributes of the same names."""
    same = {f.name: getattr(row, f.name) for f in dataclasses.fields(record) if f.name not in given}
    return record(**given, **same)


# ---------------------------------------------------------------------- rooms
def room_info(room: RoomRow, site: str | None = None, building: str | None = None) -> RoomInfo:
    """The record of a room row (in the building ``building`` of the site ``site``, when given)."""
    return _record(RoomInfo, room, needs_replan=bool(room.needs_replan), site=site, building=building)


def georef_of(room: RoomRow) -> Georeference | None:
    """The room's georeference, or ``None`` for a room without an anchor."""
    if room.anchor_lon_deg is None or room.anchor_lat_deg is None:
        return None
    return Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)


# ---------------------------------------------------------------------- recordings and walks
def recording_info(rec: RecordingRow, room_key: str, created: bool = True) -> RecordingInfo:
    """The record of a recording row."""
    status: RecordingStatus = "quarantined" if rec.status == "quarantined" else "accepted"
    return _record(RecordingInfo, rec, recording_id=rec.id, room_key=room_key, status=status, created=created)


def to_room_columns(t: RigidTransform) -> dict[str, float]:
    """A walk's ``to_room_*`` column values: the walk-to-room transform ``t``."""
    return {
        "to_room_rotation_rad": float(t.rotation_rad),
        "to_room_pivot_walk_x_m": float(t.pivot_from_m[0]),
        "to_room_pivot_walk_y_m": float(t.pivot_from_m[1]),
        "to_room_pivot_room_x_m": float(t.pivot_to_m[0]),
        "to_room_pivot_room_y_m": float(t.pivot_to_m[1]),
    }


def to_room_of(row: _ToRoomColumns) -> RigidTransform:
    """The walk-to-room transform of a walk row's ``to_room_*`` columns."""
    return RigidTransform(
        row.to_room_rotation_rad,
        (row.to_room_pivot_walk_x_m, row.to_room_pivot_walk_y_m),
        (row.to_room_pivot_room_x_m, row.to_room_pivot_room_y_m),
    )


def walk_columns(walk: Walk) -> dict[str, Any]:
    """A walk's trajectory columns: ``t_s`` (n,) s, ``xy_m`` (n, 2) m and their summary numbers."""
    return {
        "t_s": walk.t_s,
        "xy_m": walk.xy_m,
        "n_samples": walk.n_samples,
        "length_m": walk.length_m,
        "duration_s": walk.duration_s,
    }


def walk_row(
    rec: RecordingRow,
    walk_index: int,
    walk: Walk,
    trim_start_s: float | None,
    trim_end_s: float | None,
    odometry: dict[str, Any],
    frame: WalkFrame,
) -> WalkRow:
    """A new walk row of the recording ``rec``, its frame in typed columns."""
    return WalkRow(
        recording_id=rec.id,
        room_id=rec.room_id,
        walk_index=walk_index,
        **walk_columns(walk),
        trim_start_s=trim_start_s,
        trim_end_s=trim_end_s,
        odometry=odometry,
        north_up=frame.north_up,
        anchor_lon_deg=None if frame.anchor is None else frame.anchor.lon_deg,
        anchor_lat_deg=None if frame.anchor is None else frame.anchor.lat_deg,
        **to_room_columns(frame.to_room),
    )


def walk_frame_of(row: _FrameColumns) -> WalkFrame:
    """The :class:`~w2m_core.types.WalkFrame` of a walk row's frame columns."""
    lon, lat = row.anchor_lon_deg, row.anchor_lat_deg
    anchor = None if lon is None or lat is None else GeoAnchor(lon, lat)
    return WalkFrame(bool(row.north_up), anchor, to_room_of(row))


def stored_walk(row: WalkRow, room_key: str) -> StoredWalk:
    """The record of a walk row."""
    return _record(
        StoredWalk,
        row,
        walk_id=row.id,
        room_key=room_key,
        walk=Walk(row.t_s, row.xy_m),
        frame=walk_frame_of(row),
        odometry=dict(row.odometry or {}),
    )


# ---------------------------------------------------------------------- plans
def plan_summary(row: FloorPlanRow, room_key: str) -> PlanSummary:
    """The plain columns of a plan row."""
    return _record(
        PlanSummary, row, room_key=room_key, plan_id=row.id, has_erased_inputs=bool(row.has_erased_inputs)
    )


def grid_row(plan_id: int, plan: Plan, room_to_grid: RigidTransform) -> dict[str, Any]:
    """The ``confidence_grids`` row of a plan (labels, probabilities, room-to-grid transform), as columns."""
    conf = plan.confidence
    return {
        "plan_id": plan_id,
        "n_cells": plan.grid.n_cells,
        "cell_size_m": float(plan.grid.cell_size_m),
        "rotation_rad": float(room_to_grid.rotation_rad),
        "pivot_room_x_m": float(room_to_grid.pivot_from_m[0]),
        "pivot_room_y_m": float(room_to_grid.pivot_from_m[1]),
        "pivot_grid_x_m": float(room_to_grid.pivot_to_m[0]),
        "pivot_grid_y_m": float(room_to_grid.pivot_to_m[1]),
        "cells": plan.grid.cells,
        "seg_h": plan.grid.seg_h,
        "seg_v": plan.grid.seg_v,
        "interior_prob": None if conf is None else conf.interior_prob,
        "furniture_prob": None if conf is None else conf.furniture_prob,
        "door_prob_h": None if conf is None else conf.door_prob_h,
        "door_prob_v": None if conf is None else conf.door_prob_v,
    }


def stored_plan(
    row: FloorPlanRow,
    room_key: str,
    doors: list[PlanDoorRow],
    furn: list[PlanFurnitureRow],
    g: ConfidenceGridRow,
    walks: list[PlanWalkRow],
) -> StoredPlan:
    """The record of a plan row with its door, furniture, grid and walk rows (the plan in the room frame).

    Raises
    ------
    StorageError
        The stored footprint is not a polygon, or a door not a line.
    """
    confidence = None
    if g.interior_prob is not None:
        assert g.furniture_prob is not None and g.door_prob_h is not None and g.door_prob_v is not None
        confidence = CellConfidence(g.interior_prob, g.furniture_prob, g.door_prob_h, g.door_prob_v)
    footprint = row.footprint
    if not isinstance(footprint, Polygon):
        raise StorageError(f"plan {row.id}: the stored footprint is a {footprint.geom_type}, not a Polygon")
    door_geoms: list[LineString] = []
    for d in doors:
        if not isinstance(d.geom, LineString):
            raise StorageError(f"plan {row.id}: door {d.door_index} is not a LineString")
        door_geoms.append(d.geom)
    furn_polys = [f.geom for f in furn if isinstance(f.geom, Polygon)]
    plan = Plan(
        footprint=footprint,
        doors=tuple(door_geoms),
        furniture=MultiPolygon(furn_polys),
        footprint_confidence=row.footprint_confidence,
        door_confidences=tuple(d.confidence for d in doors),
        furniture_confidences=tuple(f.confidence for f in furn),
        grid=FloorPlanGrid(g.cells, g.seg_h, g.seg_v, g.cell_size_m),
        transform=RigidTransform(
            g.rotation_rad, (g.pivot_room_x_m, g.pivot_room_y_m), (g.pivot_grid_x_m, g.pivot_grid_y_m)
        ),
        model_version=row.model_version,
        n_walks=row.n_walks,
        confidence=confidence,
        registration=registration_of(walks),
        extra=dict(row.extra or {}),
    )
    return StoredPlan(plan_summary(row, room_key), plan, tuple(w.walk_id for w in walks))


def registration_of(walks: list[PlanWalkRow]) -> RoomRegistration | None:
    """The registration of a plan's walks, in position order (``None`` for a plan of one walk)."""
    if len(walks) < 2:
        return None
    return RoomRegistration(
        np.array([1.0 if w.registration_score is None else w.registration_score for w in walks]),
        np.array([np.inf if w.registration_margin is None else w.registration_margin for w in walks]),
        np.array([bool(w.fused) for w in walks]),
    )


def plan_walk_rows(
    plan_id: int, walk_ids: list[int], registration: RoomRegistration | None
) -> list[dict[str, Any]]:
    """The ``plan_walks`` rows of a plan: each walk's position, id and registration."""
    rows: list[dict[str, Any]] = [
        {"plan_id": plan_id, "position": k, "walk_id": w} for k, w in enumerate(walk_ids)
    ]
    if registration is not None:
        for row, score, margin, fused in zip(
            rows, registration.scores, registration.margins, registration.fused, strict=True
        ):
            row["registration_score"] = float(score)
            row["registration_margin"] = float(margin) if np.isfinite(margin) else None
            row["fused"] = bool(fused)
    return rows
