"""Hand-made plans and stored walks for the storage tests."""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from shapely.geometry import LineString, MultiPolygon, box
from sqlalchemy import text
from sqlalchemy.engine import make_url

from storage.engine import make_engine, normalise_url
from storage.repository import Repository
from tests.common import rect_cells, rectangle_loop
from w2m_core.grid import make_grid
from w2m_core.types import CellConfidence, GeoAnchor, Plan, RigidTransform, WalkFrame

N_CELLS = 16
ENABLE = (
    "PostgreSQL tests are off: set W2M_TEST_POSTGRES_URL=postgresql+psycopg://USER@HOST:5432/postgres "
    "(a role that may create databases, on a server with PostGIS 3) to run them"
)
KEY = b"test-contributor-key-0123456789"
TABLES = (
    "confidence_grids",
    "plan_walks",
    "plan_doors",
    "plan_furniture",
    "floor_plans",
    "walks",
    "recordings",
    "rooms",
    "buildings",
    "sites",
    "erased_recordings",
    "erased_contributors",
)


def postgres_admin_url() -> str:
    url = os.environ.get("W2M_TEST_POSTGRES_URL")
    if not url:
        if os.environ.get("W2M_REQUIRE_POSTGRES") == "1":
            pytest.fail(ENABLE + " (W2M_REQUIRE_POSTGRES=1 forbids skipping)")
        pytest.skip(ENABLE)
    return url


def create_pg_database(prefix: str = "w2m_test") -> tuple[str, Callable[[], None]]:
    """A new, empty database on the test server; returns its URL and a function that drops it."""
    admin = normalise_url(postgres_admin_url())
    name = f"{prefix}_{uuid.uuid4().hex[:12]}"
    eng = make_engine(admin, isolation_level="AUTOCOMMIT")
    with eng.connect() as c:
        c.execute(text(f'CREATE DATABASE "{name}"'))
    eng.dispose()

    def drop() -> None:
        e = make_engine(admin, isolation_level="AUTOCOMMIT")
        with e.connect() as c:
            c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        e.dispose()

    return admin.set(database=name).render_as_string(hide_password=False), drop


def is_postgres(url: str) -> bool:
    return make_url(url).get_backend_name() == "postgresql"


def random_confidence(seed: int = 0, n: int = N_CELLS) -> CellConfidence:
    rng = np.random.default_rng(seed)
    return CellConfidence(
        rng.random((n, n), dtype=np.float32),
        rng.random((n, n), dtype=np.float32),
        rng.random((n + 1, n), dtype=np.float32),
        rng.random((n, n + 1), dtype=np.float32),
    )


def box_plan(
    w_m: float = 5.0,
    h_m: float = 4.0,
    n_doors: int = 1,
    confidence: float = 0.8,
    model_version: str = "test-1",
    furniture: bool = True,
    seed: int = 0,
    n_walks: int = 1,
) -> Plan:
    """A w x h box with doors on its bottom wall and one 1 x 1 m furniture block."""
    doors = tuple(LineString([(0.5 + 1.5 * k, 0.0), (1.4 + 1.5 * k, 0.0)]) for k in range(n_doors))
    furn = MultiPolygon([box(w_m - 1.5, h_m - 1.5, w_m - 0.5, h_m - 0.5)] if furniture else [])
    grid = make_grid(rect_cells(2, 12, 2, 14, N_CELLS), cell_size_m=0.25)
    return Plan(
        footprint=box(0.0, 0.0, w_m, h_m),
        doors=doors,
        furniture=furn,
        footprint_confidence=confidence,
        door_confidences=tuple(confidence for _ in doors),
        furniture_confidences=tuple(confidence for _ in furn.geoms),
        grid=grid,
        transform=RigidTransform(0.1, (1.0, 2.0), (8.0, 8.0)),
        model_version=model_version,
        n_walks=n_walks,
        confidence=random_confidence(seed),
        extra={"note": "hand-made"},
    )


def ingest_walk(
    repo: Repository,
    room_key: str,
    contributor: str = "device-A",
    salt: str = "",
    odometry: dict[str, Any] | None = None,
    anchor: GeoAnchor | None = None,
) -> int:
    """Ingest a recording (bytes unique per salt) with its walk, as the flows do; returns the walk id.

    The walk's ``to_room`` is the identity until a plan places it (``save_plan(walk_frames=...)``, or
    its geo ``anchor`` in a georeferenced room).
    """
    repo.ensure_room(room_key)
    _, walk = repo.ingest_recording(
        room_key,
        f"recording {room_key} {contributor} {salt}".encode(),
        format="csv",
        contributor=contributor,
        walk=rectangle_loop(),
        odometry={"steps": 12} if odometry is None else odometry,
        frame=WalkFrame(north_up=anchor is not None, anchor=anchor),
    )
    assert walk is not None
    return walk.walk_id
