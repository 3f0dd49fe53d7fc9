"""Stored plans out to files: plan GeoJSON (room metres or WGS84) and PNG pictures."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
from shapely.geometry import mapping, shape

from storage.records import RoomInfo, StoredPlan, StoredWalk
from w2m_core.errors import InvalidInputError
from w2m_core.frames import walks_on_plan_grid
from w2m_core.geo import Georeference
from w2m_core.grid import walk_idm
from w2m_core.params import GridParams
from w2m_core.planfile import plan_to_geojson
from w2m_core.render import render_plan_png

__all__ = ["ExportCrs", "plan_geojson", "write_plan_png", "write_stored_geojson"]

ExportCrs = Literal["local", "EPSG:4326"]


def plan_geojson(stored: StoredPlan, room: RoomInfo, crs: ExportCrs = "local") -> dict[str, Any]:
    """The plan GeoJSON of a stored version, in room metres or (georeferenced rooms) WGS84 lon/lat.

    Raises
    ------
    InvalidInputError
        ``crs="EPSG:4326"`` for a room without georeference, or an unknown ``crs``.
    """
    doc = plan_to_geojson(stored.plan)
    doc["properties"].update(
        {"room_key": room.room_key, "version": stored.version, "plan_id": stored.summary.plan_id}
    )
    if crs == "local":
        return doc
    if crs != "EPSG:4326":
        raise InvalidInputError(f"crs={crs!r}; use 'local' (room metres) or 'EPSG:4326'")
    if not room.is_georeferenced:
        raise InvalidInputError(
            f"room {room.room_key!r} has no georeference; export it in local metres or add an anchor"
        )
    assert room.anchor_lon_deg is not None and room.anchor_lat_deg is not None
    georef = Georeference(room.anchor_lon_deg, room.anchor_lat_deg, room.heading_deg or 0.0)
    for feat in doc["features"]:
        feat["geometry"] = mapping(georef.local_to_wgs84(shape(feat["geometry"])))
    doc["properties"]["crs"] = "EPSG:4326"
    doc.pop("crs", None)
    return doc


def write_stored_geojson(
    stored: StoredPlan, room: RoomInfo, path: str | os.PathLike[str], crs: ExportCrs = "local"
) -> Path:
    """Write :func:`plan_geojson` to ``path`` (atomically); returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(plan_geojson(stored, room, crs), allow_nan=False))
    os.replace(tmp, out)
    return out


def write_plan_png(
    stored: StoredPlan, walks: list[StoredWalk], path: str | os.PathLike[str], title: str = ""
) -> Path:
    """Draw a stored version: the walks' inverse-distance map, the plan and its interior confidence.

    ``walks`` are the room's stored walks; those of the version (still present) are drawn.
    """
    plan = stored.plan
    by_id = {w.walk_id: w for w in walks}
    used = [by_id[w] for w in stored.walk_ids if w is not None and w in by_id]
    n = plan.grid.cells.shape[0]
    grid = GridParams(n_cells=n, cell_size_m=plan.grid.cell_size_m)
    on_grid = walks_on_plan_grid(plan, [w.framed for w in used])
    idm = (
        np.max(np.stack([walk_idm(w, grid) for w in on_grid]), 0) if on_grid else np.zeros((n, n), np.float32)
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return render_plan_png(
        out,
        idm=idm,
        plan_grid=plan.grid,
        walk_xy_grid_m=np.concatenate([w.xy_m for w in on_grid]) if on_grid else None,
        title=title or f"{stored.summary.room_key} v{stored.version} ({plan.model_version})",
        confidence=plan.confidence,
    )
