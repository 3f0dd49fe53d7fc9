"""Analyst views with site, building, first-version flag and contributor count; RFC 7946 geometry text.

Every row of ``current_floor_plans``, ``floor_plan_history``, ``current_doors`` and
``current_furniture`` gains, after all of its former columns (which stay as they were):

- ``site``, ``building``: the names of the room's site and building (``room.json``; NULL when unknown);
- ``is_first_version``: whether this version is the room's first (a new room, not a re-planned one);
- ``n_contributors``: the number of distinct contributors of the plan's walks still stored (erased
  walks no longer count); never their ids.

The views read ``sites``, ``buildings``, ``plan_walks``, ``walks`` and ``recordings`` with their
owner's rights, so the read-only role ``w2m_analyst`` (PostgreSQL) still reads the views and nothing
else; its grants are renewed with the views.

The stored geometry texts (``footprint_wkt``, ``footprint_geojson``, ``footprint_lonlat_geojson`` of
``floor_plans``; ``wkt``, ``geojson``, ``lonlat_geojson`` of ``plan_furniture`` and ``plan_doors``)
are rewritten in the winding of the plan files (RFC 7946: exteriors counter-clockwise, holes
clockwise), the WGS84 text with 7 decimals (about 1 cm), as walk2map writes them from now on; the
geometry columns stay as stored. Downgrading restores the views of 0002; the texts keep the new
winding (the same geometry) and precision.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-18 10:00:00
"""

from __future__ import annotations

import importlib.util
import itertools
import json
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import shapely
import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ANALYST_ROLE = "w2m_analyst"
VIEWS = ("current_floor_plans", "floor_plan_history", "current_doors", "current_furniture")
WGS84_DIGITS = 7

_IS_CURRENT = (
    "NOT EXISTS (SELECT 1 FROM floor_plans newer "
    "WHERE newer.room_id = fp.room_id AND newer.version > fp.version)"
)
_IS_FIRST = (
    "NOT EXISTS (SELECT 1 FROM floor_plans older "
    "WHERE older.room_id = fp.room_id AND older.version < fp.version)"
)
_N_CONTRIBUTORS = (
    "(SELECT COUNT(DISTINCT rec.contributor_id) FROM plan_walks pw "
    "JOIN walks w ON w.id = pw.walk_id JOIN recordings rec ON rec.id = w.recording_id "
    "WHERE pw.plan_id = fp.id)"
)
_PLACE = "LEFT JOIN buildings b ON b.id = r.building_id LEFT JOIN sites s ON s.id = b.site_id"


def _flag(condition: str, postgres: bool) -> str:
    """A boolean column: native on PostgreSQL, 0/1 on SQLite (as ``is_current``)."""
    return condition if postgres else f"CASE WHEN {condition} THEN 1 ELSE 0 END"


def _views(postgres: bool) -> dict[str, str]:
    fp_geom = (
        ",\n    fp.footprint AS footprint_geom, fp.footprint_wgs84 AS footprint_wgs84_geom"
        if postgres
        else ""
    )
    part_geom = ",\n    p.geom AS geom, p.geom_wgs84 AS wgs84_geom" if postgres else ""
    added = (
        f",\n    s.name AS site, b.name AS building, {_flag(_IS_FIRST, postgres)} AS is_first_version,"
        f"\n    {_N_CONTRIBUTORS} AS n_contributors"
    )
    return {
        "current_floor_plans": f"""
SELECT r.room_key, r.id AS room_id, fp.id AS plan_id, fp.version, fp.created_at, fp.model_version,
    fp.n_walks, fp.area_m2, fp.n_doors, fp.furniture_area_m2, fp.mean_confidence,
    fp.footprint_confidence, r.needs_replan, fp.has_erased_inputs,
    r.anchor_lon_deg, r.anchor_lat_deg, r.heading_deg,
    fp.min_lon_deg, fp.min_lat_deg, fp.max_lon_deg, fp.max_lat_deg,
    fp.centroid_lon_deg, fp.centroid_lat_deg,
    fp.footprint_wkt, fp.footprint_geojson, fp.footprint_lonlat_geojson{fp_geom}{added}
FROM floor_plans fp JOIN rooms r ON r.id = fp.room_id {_PLACE}
WHERE {_IS_CURRENT}""",
        "floor_plan_history": f"""
SELECT r.room_key, r.id AS room_id, fp.id AS plan_id, fp.version, fp.created_at, fp.model_version,
    fp.param_hash, fp.n_walks, fp.area_m2, fp.n_doors, fp.furniture_area_m2, fp.mean_confidence,
    fp.footprint_confidence, fp.has_erased_inputs, {_flag(_IS_CURRENT, postgres)} AS is_current,
    fp.centroid_lon_deg, fp.centroid_lat_deg,
    fp.footprint_wkt, fp.footprint_geojson, fp.footprint_lonlat_geojson{fp_geom}{added}
FROM floor_plans fp JOIN rooms r ON r.id = fp.room_id {_PLACE}""",
        "current_doors": f"""
SELECT r.room_key, fp.id AS plan_id, fp.version, p.door_index, p.width_m, p.confidence,
    p.wkt, p.geojson, p.lonlat_geojson{part_geom}{added}
FROM plan_doors p JOIN floor_plans fp ON fp.id = p.plan_id JOIN rooms r ON r.id = fp.room_id {_PLACE}
WHERE {_IS_CURRENT}""",
        "current_furniture": f"""
SELECT r.room_key, fp.id AS plan_id, fp.version, p.furniture_index, p.area_m2, p.confidence,
    p.wkt, p.geojson, p.lonlat_geojson{part_geom}{added}
FROM plan_furniture p JOIN floor_plans fp ON fp.id = p.plan_id JOIN rooms r ON r.id = fp.room_id {_PLACE}
WHERE {_IS_CURRENT}""",
    }


def _views_of_0002(postgres: bool) -> dict[str, str]:
    """The views as migration 0002 defined them (what a downgrade restores)."""
    path = Path(__file__).with_name("0002_analyst_views.py")
    spec = importlib.util.spec_from_file_location("w2m_migration_0002", path)
    assert spec is not None and spec.loader is not None
    module: ModuleType = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    views: dict[str, str] = module._views(postgres)
    return views


def _replace_views(views: dict[str, str], postgres: bool) -> None:
    for name in reversed(VIEWS):
        op.execute(f"DROP VIEW IF EXISTS {name}")
    for name in VIEWS:
        op.execute(f"CREATE VIEW {name} AS {views[name]}")
    if postgres:
        op.execute(
            f"""
DO $$
BEGIN
    IF EXISTS (SELECT 1 FROM pg_roles WHERE rolname = '{ANALYST_ROLE}') THEN
        EXECUTE format('GRANT USAGE ON SCHEMA %I TO {ANALYST_ROLE}', current_schema());
        EXECUTE 'GRANT SELECT ON {", ".join(VIEWS)} TO {ANALYST_ROLE}';
    END IF;
END $$"""
        )


# ---------------------------------------------------------------------- geometry text in RFC 7946 winding
def _signed_area2(ring: list[list[float]]) -> float:
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in itertools.pairwise(ring))


def _wound(rings: list[list[list[float]]]) -> list[list[list[float]]]:
    """A polygon's rings, the exterior counter-clockwise and the holes clockwise."""
    out = []
    for k, ring in enumerate(rings):
        area2 = _signed_area2(ring)
        out.append(ring[::-1] if area2 != 0 and (area2 > 0) != (k == 0) else ring)
    return out


def _rounded(coords: Any, digits: int | None) -> Any:
    if digits is None:
        return coords
    if coords and isinstance(coords[0], int | float):
        return [round(float(c), digits) + 0.0 for c in coords]
    return [_rounded(c, digits) for c in coords]


def _geojson_text(text: str | None, digits: int | None = None) -> str | None:
    """``text`` (a GeoJSON geometry) in RFC 7946 winding, coordinates rounded to ``digits``."""
    if text is None:
        return None
    obj = json.loads(text)
    coords = _rounded(obj.get("coordinates"), digits)
    if obj.get("type") == "Polygon":
        coords = _wound(coords)
    elif obj.get("type") == "MultiPolygon":
        coords = [_wound(p) for p in coords]
    return json.dumps({**obj, "coordinates": coords}, separators=(",", ":"))


def _wkt_text(text: str) -> str:
    out: str = shapely.to_wkt(
        shapely.orient_polygons(shapely.from_wkt(text)), rounding_precision=6, trim=True
    )
    return out


def _rewind_texts(table: str, key: Sequence[str], prefix: str) -> None:
    """Rewrite the WKT / GeoJSON / WGS84 GeoJSON texts of every row of ``table`` that needs it."""
    cols = [f"{prefix}wkt", f"{prefix}geojson", f"{prefix}lonlat_geojson"]
    t = sa.table(table, *(sa.column(c) for c in (*key, *cols)))
    bind = op.get_bind()
    updates = []
    for row in bind.execute(sa.select(*(t.c[c] for c in (*key, *cols)))).mappings():
        new = {
            cols[0]: _wkt_text(row[cols[0]]),
            cols[1]: _geojson_text(row[cols[1]]),
            cols[2]: _geojson_text(row[cols[2]], WGS84_DIGITS),
        }
        if any(new[c] != row[c] for c in cols):
            updates.append({**{f"k_{c}": row[c] for c in key}, **{f"v_{c}": v for c, v in new.items()}})
    if updates:
        where = sa.and_(*(t.c[c] == sa.bindparam(f"k_{c}") for c in key))
        bind.execute(t.update().where(where).values({c: sa.bindparam(f"v_{c}") for c in cols}), updates)


def upgrade() -> None:
    """Apply this migration."""
    postgres = op.get_bind().dialect.name == "postgresql"
    _replace_views(_views(postgres), postgres)
    _rewind_texts("floor_plans", ("id",), "footprint_")
    _rewind_texts("plan_furniture", ("plan_id", "furniture_index"), "")
    _rewind_texts("plan_doors", ("plan_id", "door_index"), "")


def downgrade() -> None:
    """Revert this migration (the views of 0002; the texts keep their RFC 7946 winding)."""
    postgres = op.get_bind().dialect.name == "postgresql"
    _replace_views(_views_of_0002(postgres), postgres)
