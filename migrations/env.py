"""Alembic environment of walk2map.

Batch mode on SQLite, the models' naming convention, and the PostGIS-only indexes and tables kept
out of SQLite comparisons.
"""

from __future__ import annotations

from typing import Any

from alembic import context
from sqlalchemy import Connection, LargeBinary
from sqlalchemy.dialects.postgresql.base import ischema_names as pg_ischema_names
from sqlalchemy.types import NullType

from storage.columns import Geometry, ReflectedGeometry
from storage.engine import make_engine
from storage.schema import Base
from storage.settings import get_settings

config = context.config
target_metadata = Base.metadata

# Tables that PostGIS owns; never ours to create or drop.
_FOREIGN_TABLES = {"spatial_ref_sys", "geometry_columns", "geography_columns"}


def _include_object(obj: Any, name: str | None, type_: str, reflected: bool, compare_to: Any) -> bool:
    if type_ == "table" and name in _FOREIGN_TABLES:
        return False
    if type_ == "index":
        dialects = (getattr(obj, "info", None) or {}).get("dialects")
        if dialects is None and compare_to is not None:
            dialects = (getattr(compare_to, "info", None) or {}).get("dialects")
        if dialects is not None and context.get_context().dialect.name not in dialects:
            return False
    return True


# Reflect PostGIS columns as geometry (with their SRID) instead of an unknown type.
pg_ischema_names.setdefault("geometry", ReflectedGeometry)


def _compare_type(
    ctx: Any, inspected: Any, metadata_col: Any, inspected_type: Any, metadata_type: Any
) -> bool | None:
    """Geometry: PostGIS columns must have the model's SRID; on SQLite a BLOB is right."""
    if isinstance(metadata_type, Geometry):
        if isinstance(inspected_type, ReflectedGeometry):
            return inspected_type.srid != metadata_type.srid
        return not isinstance(inspected_type, LargeBinary | NullType)
    return None


def _url() -> str:
    x = context.get_x_argument(as_dictionary=True)
    return x.get("url") or config.get_main_option("sqlalchemy.url") or get_settings().resolved_database_url()


def _run(connection: Connection) -> None:
    sqlite = connection.dialect.name == "sqlite"
    if sqlite and not connection.in_transaction():
        # Batch mode recreates tables; with foreign keys on, dropping the old copy would cascade.
        connection.connection.driver_connection.execute("PRAGMA foreign_keys=OFF")  # type: ignore[union-attr]
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=connection.dialect.name == "sqlite",
        include_object=_include_object,
        compare_type=_compare_type,
        user_module_prefix="storage.columns.",
    )
    try:
        with context.begin_transaction():
            context.run_migrations()
    finally:
        if sqlite and not connection.in_transaction():
            connection.connection.driver_connection.execute("PRAGMA foreign_keys=ON")  # type: ignore[union-attr]


def run_migrations_offline() -> None:
    """Emit SQL for ``alembic upgrade --sql``."""
    context.configure(url=_url(), target_metadata=target_metadata, literal_binds=True, render_as_batch=True)
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    """Run against a live connection (given by storage.migrate, or from the URL)."""
    connection = config.attributes.get("connection")
    if connection is not None:
        _run(connection)
        return
    engine = make_engine(_url())
    try:
        with engine.connect() as conn:
            _run(conn)
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
