"""Stored plans out to files: plan GeoJSON (WGS84 or, for rooms without georeference, room metres) and PNG pictures."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

from shapely.geometry import shape

from storage.export_files import write_atomic
from storage.records import RoomInfo, StoredPlan, StoredWalk
from w2m_core.errors import InvalidInputError
from w2m_core.frames import walks_on_plan_grid
from w2m_core.geo import Georeference
from w2m_core.planfile import WGS84_DIGITS, geojson_geometry, plan_to_geojson
from w2m_core.render import render_room_png

__all__ = ["ExportCrs", "export_crs", "plan_geojson", "write_plan_png", "write_stored_geojson"]

ExportCrs = Literal["auto", "local", "EPSG:4326"]
"""``auto``: WGS84 where the room is georeferenced, else local room metres."""


def export_crs(room: RoomInfo, crs: str = "auto") -> Literal["local", "EPSG:4326"]:
    """The CRS an export of ``room`` is written in: ``crs``, with ``"auto"`` resolved.

    Raises
    ------
    InvalidInputError
        ``crs="EPSG:4326"`` for a room without georeference, or an unknown ``crs``.
    """
    if crs == "auto":
        return "EPSG:4326" if room.is_georeferenced else "local"
    if crs == "local":
        return "local"
    if crs != "EPSG:4326":
        raise InvalidInputError(
            f"crs={crs!r}; use 'auto' (WGS84 where georeferenced), 'local' (room metres) or 'EPSG:4326'"
        )
    if not room.is_georeferenced:
        raise InvalidInputError(
            f"room {room.room_key!r} has no georeference; export it in local metres or add an anchor"
        )
    return "EPSG:4326"


def plan_geojson(stored: StoredPlan, room: RoomInfo, crs: ExportCrs = "auto") -> dict[str, Any]:
    """The plan GeoJSON of a stored version, in room metres or (georeferenced rooms) WGS84 lon/lat.

    Feature ids are ``"{room_key}/v{version}/{kind}-{k}"``: the same on every export of the version.
    WGS84 files (``properties.crs = "EPSG:4326"``, no ``crs`` member, as RFC 7946) carry
    :data:`~w2m_core.planfile.WGS84_DIGITS` decimals; local files name the local engineering CRS of
    the room frame in their ``crs`` member (:func:`w2m_core.planfile.local_crs_wkt`), so GDAL reads
    them as metres, never as degrees. Polygons follow the RFC 7946 winding either way.

    Raises
    ------
    InvalidInputError
        See :func:`export_crs`.
    """
    target = export_crs(room, crs)
    prefix = f"{room.room_key}/v{stored.version}/"
    doc = plan_to_geojson(stored.plan, id_prefix=prefix, frame="room")
    doc["properties"].update(
        {"room_key": room.room_key, "version": stored.version, "plan_id": stored.summary.plan_id}
    )
    if target == "local":
        return doc
    assert room.anchor_lon_deg is not None and room.anchor_lat_deg is not None
    georef = Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)
    for feat in doc["features"]:
        lonlat = georef.local_to_wgs84(shape(feat["geometry"]))
        feat["geometry"] = geojson_geometry(lonlat, digits=WGS84_DIGITS)
    doc["properties"]["crs"] = "EPSG:4326"
    doc.pop("crs", None)
    return doc


def write_stored_geojson(
    stored: StoredPlan, room: RoomInfo, path: str | os.PathLike[str], crs: ExportCrs = "auto"
) -> Path:
    """Write :func:`plan_geojson` to ``path`` (atomically); returns the path."""
    text = json.dumps(plan_geojson(stored, room, crs), allow_nan=False)

    def write(tmp: Path) -> None:
        tmp.write_text(text)

    return write_atomic(Path(path), write)


def write_plan_png(
    stored: StoredPlan,
    walks: list[StoredWalk],
    path: str | os.PathLike[str],
    title: str = "",
    room: RoomInfo | None = None,
) -> Path:
    """Draw a stored version: the fused walks' inverse-distance map, the plan and its confidences.

    ``walks`` are the room's stored walks; those of the version (still present) are drawn, the walks
    the plan did not fuse apart from the room. A georeferenced ``room`` adds a north arrow.
    """
    plan = stored.plan
    by_id = {w.walk_id: w for w in walks}
    on_grid = [
        walks_on_plan_grid(plan, [by_id[w].framed])[0] if w is not None and w in by_id else None
        for w in stored.walk_ids
    ]
    georef = (
        Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)
        if room is not None and room.anchor_lon_deg is not None and room.anchor_lat_deg is not None
        else None
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return render_room_png(
        out,
        plan,
        on_grid,
        georef=georef,
        title=title or f"{stored.summary.room_key} v{stored.version} ({plan.model_version})",
    )
