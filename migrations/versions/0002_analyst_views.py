"""Analyst views and, on PostgreSQL, the read-only role ``w2m_analyst``.

Views: current_floor_plans, floor_plan_history, current_doors, current_furniture. The role may read
the views and nothing else.

The current version of a room is its highest version. The views expose plain columns (room key,
version, areas, counts, confidences) and geometry as WKT / GeoJSON text on every backend, plus native
PostGIS geometry (``*_geom``, ``*_wgs84_geom``) on PostgreSQL. No view exposes contributor ids.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-14 20:05:00
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ANALYST_ROLE = "w2m_analyst"
VIEWS = ("current_floor_plans", "floor_plan_history", "current_doors", "current_furniture")

_IS_CURRENT = (
    "NOT EXISTS (SELECT 1 FROM floor_plans newer "
    "WHERE newer.room_id = fp.room_id AND newer.version > fp.version)"
)


def _views(postgres: bool) -> dict[str, str]:
    fp_geom = (
        ",\n    fp.footprint AS footprint_geom, fp.footprint_wgs84 AS footprint_wgs84_geom"
        if postgres
        else ""
    )
    part_geom = ",\n    p.geom AS geom, p.geom_wgs84 AS wgs84_geom" if postgres else ""
    is_current = _IS_CURRENT if postgres else f"CASE WHEN {_IS_CURRENT} THEN 1 ELSE 0 END"
    return {
        "current_floor_plans": f"""
SELECT r.room_key, r.id AS room_id, fp.id AS plan_id, fp.version, fp.created_at, fp.model_version,
    fp.n_walks, fp.area_m2, fp.n_doors, fp.furniture_area_m2, fp.mean_confidence,
    fp.footprint_confidence, r.needs_replan, fp.has_erased_inputs,
    r.anchor_lon_deg, r.anchor_lat_deg, r.heading_deg,
    fp.min_lon_deg, fp.min_lat_deg, fp.max_lon_deg, fp.max_lat_deg,
    fp.centroid_lon_deg, fp.centroid_lat_deg,
    fp.footprint_wkt, fp.footprint_geojson, fp.footprint_lonlat_geojson{fp_geom}
FROM floor_plans fp JOIN rooms r ON r.id = fp.room_id
WHERE {_IS_CURRENT}""",
        "floor_plan_history": f"""
SELECT r.room_key, r.id AS room_id, fp.id AS plan_id, fp.version, fp.created_at, fp.model_version,
    fp.param_hash, fp.n_walks, fp.area_m2, fp.n_doors, fp.furniture_area_m2, fp.mean_confidence,
    fp.footprint_confidence, fp.has_erased_inputs, {is_current} AS is_current,
    fp.centroid_lon_deg, fp.centroid_lat_deg,
    fp.footprint_wkt, fp.footprint_geojson, fp.footprint_lonlat_geojson{fp_geom}
FROM floor_plans fp JOIN rooms r ON r.id = fp.room_id""",
        "current_doors": f"""
SELECT r.room_key, fp.id AS plan_id, fp.version, p.door_index, p.width_m, p.confidence,
    p.wkt, p.geojson, p.lonlat_geojson{part_geom}
FROM plan_doors p JOIN floor_plans fp ON fp.id = p.plan_id JOIN rooms r ON r.id = fp.room_id
WHERE {_IS_CURRENT}""",
        "current_furniture": f"""
SELECT r.room_key, fp.id AS plan_id, fp.version, p.furniture_index, p.area_m2, p.confidence,
    p.wkt, p.geojson, p.lonlat_geojson{part_geom}
FROM plan_furniture p JOIN floor_plans fp ON fp.id = p.plan_id JOIN rooms r ON r.id = fp.room_id
WHERE {_IS_CURRENT}""",
    }


def upgrade() -> None:
    """Apply this migration."""
    postgres = op.get_bind().dialect.name == "postgresql"
    for name, body in _views(postgres).items():
        op.execute(f"CREATE VIEW {name} AS {body}")
    if postgres:
        op.execute(
            f"""
DO $$
BEGIN
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = '{ANALYST_ROLE}') THEN
        CREATE ROLE {ANALYST_ROLE} NOLOGIN;
    END IF;
EXCEPTION WHEN insufficient_privilege OR duplicate_object THEN
    RAISE NOTICE 'role {ANALYST_ROLE} not created (%); ask the DBA to create it and re-grant', SQLERRM;
END $$"""
        )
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


def downgrade() -> None:
    """Revert this migration."""
    postgres = op.get_bind().dialect.name == "postgresql"
    if postgres:
        op.execute(
            f"""
DO $$
BEGIN
    IF EXISTS (SELECT 1 FROM pg_roles WHERE rolname = '{ANALYST_ROLE}') THEN
        EXECUTE format('REVOKE USAGE ON SCHEMA %I FROM {ANALYST_ROLE}', current_schema());
    END IF;
END $$"""
        )
    for name in reversed(VIEWS):
        op.execute(f"DROP VIEW IF EXISTS {name}")
