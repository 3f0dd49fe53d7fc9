"""Initial schema: sites, buildings, rooms, recordings, walks, floor-plan versions, confidence grids.

On PostgreSQL it enables PostGIS and adds GiST indexes on the floor plans' geometry.

Revision ID: 0001
Revises:
Create Date: 2026-12-14 19:59:13.254762
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

import storage.columns

revision: str = "0001"
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _postgres() -> bool:
    return bool(op.get_bind().dialect.name == "postgresql")


def upgrade() -> None:
    """Apply this migration."""
    if _postgres():
        op.execute("CREATE EXTENSION IF NOT EXISTS postgis")
    op.create_table(
        "sites",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("created_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_sites")),
        sa.UniqueConstraint("name", name=op.f("uq_sites_name")),
    )
    op.create_table(
        "buildings",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("site_id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("created_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["site_id"], ["sites.id"], name=op.f("fk_buildings_site_id_sites"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_buildings")),
        sa.UniqueConstraint("site_id", "name", name=op.f("uq_buildings_site_id_name")),
    )
    op.create_table(
        "rooms",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("room_key", sa.String(length=200), nullable=False),
        sa.Column("building_id", sa.Integer(), nullable=True),
        sa.Column("anchor_lon_deg", sa.Float(), nullable=True),
        sa.Column("anchor_lat_deg", sa.Float(), nullable=True),
        sa.Column("heading_deg", sa.Float(), nullable=True),
        sa.Column("needs_replan", sa.Boolean(), nullable=False),
        sa.Column("created_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["building_id"],
            ["buildings.id"],
            name=op.f("fk_rooms_building_id_buildings"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_rooms")),
        sa.UniqueConstraint("room_key", name=op.f("uq_rooms_room_key")),
    )
    op.create_table(
        "floor_plans",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("room_id", sa.Integer(), nullable=False),
        sa.Column("version", sa.Integer(), nullable=False),
        sa.Column("created_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.Column("model_version", sa.String(length=200), nullable=False),
        sa.Column("param_hash", sa.String(length=64), nullable=False),
        sa.Column("inputs_hash", sa.String(length=64), nullable=False),
        sa.Column("n_walks", sa.Integer(), nullable=False),
        sa.Column("has_erased_inputs", sa.Boolean(), nullable=False),
        sa.Column("footprint", storage.columns.Geometry(srid=0), nullable=False),
        sa.Column("footprint_wgs84", storage.columns.Geometry(srid=4326), nullable=True),
        sa.Column("footprint_wkt", sa.Text(), nullable=False),
        sa.Column("footprint_geojson", sa.Text(), nullable=False),
        sa.Column("footprint_lonlat_geojson", sa.Text(), nullable=True),
        sa.Column("min_lon_deg", sa.Float(), nullable=True),
        sa.Column("min_lat_deg", sa.Float(), nullable=True),
        sa.Column("max_lon_deg", sa.Float(), nullable=True),
        sa.Column("max_lat_deg", sa.Float(), nullable=True),
        sa.Column("centroid_lon_deg", sa.Float(), nullable=True),
        sa.Column("centroid_lat_deg", sa.Float(), nullable=True),
        sa.Column("area_m2", sa.Float(), nullable=False),
        sa.Column("n_doors", sa.Integer(), nullable=False),
        sa.Column("furniture_area_m2", sa.Float(), nullable=False),
        sa.Column("mean_confidence", sa.Float(), nullable=False),
        sa.Column("footprint_confidence", sa.Float(), nullable=False),
        sa.Column("extra", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(
            ["room_id"], ["rooms.id"], name=op.f("fk_floor_plans_room_id_rooms"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_floor_plans")),
        sa.UniqueConstraint("room_id", "version", name=op.f("uq_floor_plans_room_id_version")),
    )
    with op.batch_alter_table("floor_plans", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_floor_plans_min_lon_deg_min_lat_deg"), ["min_lon_deg", "min_lat_deg"], unique=False
        )
    if _postgres():
        for col in ("footprint", "footprint_wgs84"):
            op.create_index(op.f(f"ix_floor_plans_{col}"), "floor_plans", [col], postgresql_using="gist")

    op.create_table(
        "recordings",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("sha256", sa.String(length=64), nullable=False),
        sa.Column("room_id", sa.Integer(), nullable=False),
        sa.Column("format", sa.String(length=32), nullable=False),
        sa.Column("size_bytes", sa.BigInteger(), nullable=False),
        sa.Column("uploaded_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.Column("contributor_id", sa.String(length=64), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("error", sa.Text(), nullable=True),
        sa.CheckConstraint("status IN ('accepted', 'quarantined')", name=op.f("ck_recordings_status")),
        sa.ForeignKeyConstraint(
            ["room_id"], ["rooms.id"], name=op.f("fk_recordings_room_id_rooms"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_recordings")),
        sa.UniqueConstraint("sha256", name=op.f("uq_recordings_sha256")),
    )
    with op.batch_alter_table("recordings", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_recordings_contributor_id"), ["contributor_id"], unique=False)
        batch_op.create_index(batch_op.f("ix_recordings_room_id"), ["room_id"], unique=False)

    op.create_table(
        "confidence_grids",
        sa.Column("plan_id", sa.Integer(), nullable=False),
        sa.Column("n_cells", sa.Integer(), nullable=False),
        sa.Column("cell_size_m", sa.Float(), nullable=False),
        sa.Column("rotation_rad", sa.Float(), nullable=False),
        sa.Column("pivot_room_x_m", sa.Float(), nullable=False),
        sa.Column("pivot_room_y_m", sa.Float(), nullable=False),
        sa.Column("pivot_grid_x_m", sa.Float(), nullable=False),
        sa.Column("pivot_grid_y_m", sa.Float(), nullable=False),
        sa.Column("cells", storage.columns.CompressedArray(), nullable=False),
        sa.Column("seg_h", storage.columns.CompressedArray(), nullable=False),
        sa.Column("seg_v", storage.columns.CompressedArray(), nullable=False),
        sa.Column("interior_prob", storage.columns.CompressedArray(), nullable=True),
        sa.Column("furniture_prob", storage.columns.CompressedArray(), nullable=True),
        sa.Column("door_prob_h", storage.columns.CompressedArray(), nullable=True),
        sa.Column("door_prob_v", storage.columns.CompressedArray(), nullable=True),
        sa.ForeignKeyConstraint(
            ["plan_id"],
            ["floor_plans.id"],
            name=op.f("fk_confidence_grids_plan_id_floor_plans"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("plan_id", name=op.f("pk_confidence_grids")),
    )
    op.create_table(
        "plan_doors",
        sa.Column("plan_id", sa.Integer(), nullable=False),
        sa.Column("door_index", sa.Integer(), nullable=False),
        sa.Column("geom", storage.columns.Geometry(srid=0), nullable=False),
        sa.Column("geom_wgs84", storage.columns.Geometry(srid=4326), nullable=True),
        sa.Column("wkt", sa.Text(), nullable=False),
        sa.Column("geojson", sa.Text(), nullable=False),
        sa.Column("lonlat_geojson", sa.Text(), nullable=True),
        sa.Column("width_m", sa.Float(), nullable=False),
        sa.Column("confidence", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["plan_id"],
            ["floor_plans.id"],
            name=op.f("fk_plan_doors_plan_id_floor_plans"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("plan_id", "door_index", name=op.f("pk_plan_doors")),
    )
    op.create_table(
        "plan_furniture",
        sa.Column("plan_id", sa.Integer(), nullable=False),
        sa.Column("furniture_index", sa.Integer(), nullable=False),
        sa.Column("geom", storage.columns.Geometry(srid=0), nullable=False),
        sa.Column("geom_wgs84", storage.columns.Geometry(srid=4326), nullable=True),
        sa.Column("wkt", sa.Text(), nullable=False),
        sa.Column("geojson", sa.Text(), nullable=False),
        sa.Column("lonlat_geojson", sa.Text(), nullable=True),
        sa.Column("area_m2", sa.Float(), nullable=False),
        sa.Column("confidence", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["plan_id"],
            ["floor_plans.id"],
            name=op.f("fk_plan_furniture_plan_id_floor_plans"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("plan_id", "furniture_index", name=op.f("pk_plan_furniture")),
    )
    op.create_table(
        "walks",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("recording_id", sa.Integer(), nullable=False),
        sa.Column("room_id", sa.Integer(), nullable=False),
        sa.Column("walk_index", sa.Integer(), nullable=False),
        sa.Column("t_s", storage.columns.CompressedArray(), nullable=False),
        sa.Column("xy_m", storage.columns.CompressedArray(), nullable=False),
        sa.Column("n_samples", sa.Integer(), nullable=False),
        sa.Column("length_m", sa.Float(), nullable=False),
        sa.Column("duration_s", sa.Float(), nullable=False),
        sa.Column("trim_start_s", sa.Float(), nullable=True),
        sa.Column("trim_end_s", sa.Float(), nullable=True),
        sa.Column("odometry", sa.JSON(), nullable=False),
        sa.Column("to_room_rotation_rad", sa.Float(), nullable=False),
        sa.Column("to_room_pivot_walk_x_m", sa.Float(), nullable=False),
        sa.Column("to_room_pivot_walk_y_m", sa.Float(), nullable=False),
        sa.Column("to_room_pivot_room_x_m", sa.Float(), nullable=False),
        sa.Column("to_room_pivot_room_y_m", sa.Float(), nullable=False),
        sa.Column("created_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["recording_id"],
            ["recordings.id"],
            name=op.f("fk_walks_recording_id_recordings"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["room_id"], ["rooms.id"], name=op.f("fk_walks_room_id_rooms"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_walks")),
        sa.UniqueConstraint("recording_id", "walk_index", name=op.f("uq_walks_recording_id_walk_index")),
    )
    with op.batch_alter_table("walks", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_walks_room_id"), ["room_id"], unique=False)

    op.create_table(
        "plan_walks",
        sa.Column("plan_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("walk_id", sa.Integer(), nullable=True),
        sa.ForeignKeyConstraint(
            ["plan_id"],
            ["floor_plans.id"],
            name=op.f("fk_plan_walks_plan_id_floor_plans"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["walk_id"], ["walks.id"], name=op.f("fk_plan_walks_walk_id_walks"), ondelete="SET NULL"
        ),
        sa.PrimaryKeyConstraint("plan_id", "position", name=op.f("pk_plan_walks")),
    )
    with op.batch_alter_table("plan_walks", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_plan_walks_walk_id"), ["walk_id"], unique=False)
    if _postgres():
        # The arrays are zlib-compressed already: keep them out of line without a second compression.
        for table, cols in (
            ("walks", ("t_s", "xy_m")),
            (
                "confidence_grids",
                ("cells", "seg_h", "seg_v", "interior_prob", "furniture_prob", "door_prob_h", "door_prob_v"),
            ),
        ):
            for col in cols:
                op.execute(f"ALTER TABLE {table} ALTER COLUMN {col} SET STORAGE EXTERNAL")


def downgrade() -> None:
    """Revert this migration."""
    if _postgres():
        for col in ("footprint", "footprint_wgs84"):
            op.drop_index(op.f(f"ix_floor_plans_{col}"), table_name="floor_plans")
    with op.batch_alter_table("plan_walks", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_plan_walks_walk_id"))

    op.drop_table("plan_walks")
    with op.batch_alter_table("walks", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_walks_room_id"))

    op.drop_table("walks")
    op.drop_table("plan_furniture")
    op.drop_table("plan_doors")
    op.drop_table("confidence_grids")
    with op.batch_alter_table("recordings", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_recordings_room_id"))
        batch_op.drop_index(batch_op.f("ix_recordings_contributor_id"))

    op.drop_table("recordings")
    with op.batch_alter_table("floor_plans", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_floor_plans_min_lon_deg_min_lat_deg"))

    op.drop_table("floor_plans")
    op.drop_table("rooms")
    op.drop_table("buildings")
    op.drop_table("sites")
