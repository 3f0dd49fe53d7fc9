"""The viewer's JSON documents, built from the repository's records (no SQL, no HTTP here).

Rooms, plan versions, a plan version as GeoJSON with its walks, the plans of a building. Geometry
comes out as the plan exports write it (:func:`storage.exports.plan_geojson`): WGS84 lon/lat for a
georeferenced room, room metres otherwise; walks are added as features of kind ``walk``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from shapely.geometry import LineString

from storage.exports import plan_geojson
from storage.records import PlanSummary, RoomInfo, StoredPlan, StoredWalk
from w2m_core.geo import Georeference
from w2m_core.planfile import WGS84_DIGITS, geojson_geometry

__all__ = [
    "WALK_SIMPLIFY_M",
    "building_document",
    "georeference_of",
    "plan_document",
    "room_json",
    "summary_json",
    "walk_fused_flags",
]

WALK_SIMPLIFY_M = 0.02
"""Walks are sent simplified to this tolerance (metres): well under a drawn line's width."""

_LOCAL_DIGITS = 3  # 1 mm


def georeference_of(room: RoomInfo) -> Georeference | None:
    """The room's :class:`~w2m_core.geo.Georeference`, or ``None`` for a room in a local frame."""
    if room.anchor_lon_deg is None or room.anchor_lat_deg is None:
        return None
    return Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)


def summary_json(s: PlanSummary, n_fused: int | None = None) -> dict[str, Any]:
    """One plan version's plain columns (``n_walks_fused``: how many of its walks it fused)."""
    return {
        "version": s.version,
        "plan_id": s.plan_id,
        "created_at": s.created_at.isoformat(),
        "model_version": s.model_version,
        "n_walks": s.n_walks,
        "n_walks_fused": n_fused,
        "area_m2": round(s.area_m2, 3),
        "n_doors": s.n_doors,
        "furniture_area_m2": round(s.furniture_area_m2, 3),
        "mean_confidence": round(s.mean_confidence, 4),
        "has_erased_inputs": s.has_erased_inputs,
    }


def room_json(room: RoomInfo, current: PlanSummary | None = None) -> dict[str, Any]:
    """A room: key, site and building (``None`` for a room in no building), georeference, current plan."""
    return {
        "room_key": room.room_key,
        "site": room.site,
        "building": room.building,
        "georeferenced": room.is_georeferenced,
        "anchor_lon_deg": room.anchor_lon_deg,
        "anchor_lat_deg": room.anchor_lat_deg,
        "heading_deg": room.heading_deg,
        "needs_replan": room.needs_replan,
        "current": None if current is None else summary_json(current),
    }


def walk_fused_flags(stored: StoredPlan) -> tuple[bool, ...]:
    """Per walk of the version (input order), whether the plan fused it (used its evidence).

    A plan without a registration (one walk, or walks taken as they are) fused every walk.
    """
    reg = stored.plan.registration
    n = len(stored.walk_ids)
    if reg is None or reg.n_walks != n:
        return (True,) * n
    return tuple(bool(f) for f in reg.fused)


def _walk_line_room_m(w: StoredWalk) -> LineString:
    """The walk in its room's frame (through its ``to_room``), simplified for drawing."""
    xy = w.to_room.apply(w.walk.xy_m)
    line = LineString(xy) if len(xy) > 1 else LineString([xy[0], xy[0]])
    return line.simplify(WALK_SIMPLIFY_M, preserve_topology=False)


def _walk_feature(
    prefix: str, w: StoredWalk | None, walk_id: int | None, k: int, fused: bool, georef: Georeference | None
) -> dict[str, Any]:
    """A ``walk`` feature: placed in the room when fused, else without geometry (its pose is a guess).

    A walk the plan did not fuse carries its own shape (``shape_m``: metres in its own frame) so it
    can be drawn apart from the room, never where the plan's guess would put it.
    """
    props: dict[str, Any] = {
        "kind": "walk",
        "walk_id": walk_id,
        "position": k,
        "fused": fused,
        "placed": False,
        "erased": w is None,
    }
    feature: dict[str, Any] = {"type": "Feature", "id": f"{prefix}walk-{k}", "geometry": None}
    if w is None:
        feature["properties"] = props
        return feature
    props |= {
        "n_samples": w.walk.n_samples,
        "length_m": round(w.walk.length_m, 2),
        "duration_s": round(w.walk.duration_s, 1),
    }
    if fused:
        line = _walk_line_room_m(w)
        if georef is None:
            feature["geometry"] = geojson_geometry(line, digits=_LOCAL_DIGITS)
        else:
            feature["geometry"] = geojson_geometry(georef.local_to_wgs84(line), digits=WGS84_DIGITS)
        props["placed"] = True
    else:
        own = LineString(w.walk.xy_m).simplify(WALK_SIMPLIFY_M, preserve_topology=False)
        props["shape_m"] = geojson_geometry(own, digits=_LOCAL_DIGITS)["coordinates"]
    feature["properties"] = props
    return feature


def plan_document(stored: StoredPlan, room: RoomInfo, walks: Sequence[StoredWalk]) -> dict[str, Any]:
    """A plan version as a GeoJSON FeatureCollection, with its walks and its numbers.

    Parameters
    ----------
    stored : the plan version.
    room : its room (WGS84 output where it is georeferenced, room metres otherwise).
    walks : the room's stored walks (:meth:`~storage.repository.Repository.walks_of_room`).

    Returns
    -------
    dict
        :func:`storage.exports.plan_geojson` (``footprint``, ``door``, ``furniture``, ``wall``
        features, each with ``confidence`` and a stable ``id``), then one ``walk`` feature per walk
        of the version (``fused``, ``placed``; a walk the plan did not fuse has no geometry, and
        ``shape_m``, its own shape in metres, instead). ``properties`` gain ``crs`` (``"EPSG:4326"``
        or ``"local"``), ``georeferenced``, ``heading_deg``, the counts ``n_doors``,
        ``n_furniture``, the areas and confidences, ``walks_not_in_version`` (the room's other walk
        ids) and ``summary`` (:func:`summary_json`).
    """
    doc = plan_geojson(stored, room, "auto")
    georef = georeference_of(room)
    by_id = {w.walk_id: w for w in walks}
    prefix = f"{room.room_key}/v{stored.version}/"
    flags = walk_fused_flags(stored)
    for k, (wid, fused) in enumerate(zip(stored.walk_ids, flags, strict=True)):
        w = None if wid is None else by_id.get(wid)
        doc["features"].append(_walk_feature(prefix, w, wid, k, fused, georef))
    plan = stored.plan
    used = {w for w in stored.walk_ids if w is not None}
    doc["properties"].update(
        {
            "crs": "EPSG:4326" if georef is not None else "local",
            "georeferenced": georef is not None,
            "heading_deg": room.heading_deg,
            "site": room.site,
            "building": room.building,
            "area_m2": round(plan.footprint.area, 3),
            "n_doors": len(plan.doors),
            "n_furniture": len(plan.furniture.geoms),
            "furniture_area_m2": round(plan.furniture.area, 3),
            "footprint_confidence": round(plan.footprint_confidence, 4),
            "n_walks_fused": sum(flags),
            "walks_not_in_version": sorted(w.walk_id for w in walks if w.walk_id not in used),
            "summary": summary_json(stored.summary, sum(flags)),
        }
    )
    return doc


def building_document(
    site: str, building: str, rooms: Sequence[tuple[RoomInfo, StoredPlan | None]]
) -> dict[str, Any]:
    """The current plans of a building's georeferenced rooms in one WGS84 FeatureCollection.

    Every feature keeps its plan's stable id and gains ``room_key`` and ``version``. Rooms in a local
    frame (no anchor) cannot be drawn with the others: ``properties.rooms_local`` names them, and
    ``properties.rooms_without_plan`` the rooms that have no plan yet.
    """
    features: list[dict[str, Any]] = []
    placed: list[dict[str, Any]] = []
    local: list[str] = []
    no_plan: list[str] = []
    for room, stored in rooms:
        if stored is None:
            no_plan.append(room.room_key)
            continue
        if not room.is_georeferenced:
            local.append(room.room_key)
            continue
        doc = plan_geojson(stored, room, "EPSG:4326")
        for f in doc["features"]:
            f["properties"] |= {"room_key": room.room_key, "version": stored.version}
            features.append(f)
        placed.append(
            {
                "room_key": room.room_key,
                "version": stored.version,
                "area_m2": round(stored.summary.area_m2, 3),
                "n_doors": len(stored.plan.doors),
                "n_furniture": len(stored.plan.furniture.geoms),
                "mean_confidence": round(stored.summary.mean_confidence, 4),
            }
        )
    return {
        "type": "FeatureCollection",
        "features": features,
        "properties": {
            "site": site,
            "building": building,
            "crs": "EPSG:4326",
            "rooms": placed,
            "rooms_local": local,
            "rooms_without_plan": no_plan,
        },
    }
