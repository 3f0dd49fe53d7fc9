"""Typed walk frames and plan registrations: columns instead of JSON keys.

- ``walks``: ``north_up``, ``anchor_lon_deg``, ``anchor_lat_deg`` (:class:`w2m_core.types.WalkFrame`),
  moved out of the ``odometry`` JSON, where ingest used to keep them.
- ``plan_walks``: ``registration_score``, ``registration_margin`` and ``fused`` per walk of a plan
  (:class:`w2m_core.types.RoomRegistration`), moved out of the plan's ``extra`` JSON
  (``registration_scores``, ``registration_margins``, ``walks_not_fused``).

Downgrading puts them back into the JSON. Written 2026-12-16.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_FRAME_KEYS = ("north_up", "anchor_lon_deg", "anchor_lat_deg")
_REGISTRATION_KEYS = ("registration_scores", "registration_margins", "walks_not_fused")

_I, _F, _B, _J = sa.Integer, sa.Float, sa.Boolean, sa.JSON
_COLUMNS = {
    "walks": {"id": _I, "odometry": _J, "north_up": _B, "anchor_lon_deg": _F, "anchor_lat_deg": _F},
    "floor_plans": {"id": _I, "extra": _J},
    "plan_walks": {
        "plan_id": _I,
        "position": _I,
        "registration_score": _F,
        "registration_margin": _F,
        "fused": _B,
    },
}
_walks, _plans, _plan_walks = (
    sa.table(name, *(sa.column(c, kind) for c, kind in cols.items())) for name, cols in _COLUMNS.items()
)


def _float(value: Any) -> float | None:
    return None if value is None else float(value)


def upgrade() -> None:
    """Apply this migration."""
    with op.batch_alter_table("walks", schema=None) as batch_op:
        batch_op.add_column(sa.Column("north_up", sa.Boolean(), server_default=sa.false(), nullable=False))
        batch_op.add_column(sa.Column("anchor_lon_deg", sa.Float(), nullable=True))
        batch_op.add_column(sa.Column("anchor_lat_deg", sa.Float(), nullable=True))
    with op.batch_alter_table("plan_walks", schema=None) as batch_op:
        batch_op.add_column(sa.Column("registration_score", sa.Float(), nullable=True))
        batch_op.add_column(sa.Column("registration_margin", sa.Float(), nullable=True))
        batch_op.add_column(sa.Column("fused", sa.Boolean(), server_default=sa.true(), nullable=False))
    bind = op.get_bind()
    for walk_id, odo in bind.execute(sa.select(_walks.c.id, _walks.c.odometry)).all():
        odo = dict(odo or {})
        if not any(k in odo for k in _FRAME_KEYS):
            continue
        bind.execute(
            _walks.update()
            .where(_walks.c.id == walk_id)
            .values(
                north_up=bool(odo.pop("north_up", False)),
                anchor_lon_deg=_float(odo.pop("anchor_lon_deg", None)),
                anchor_lat_deg=_float(odo.pop("anchor_lat_deg", None)),
                odometry=odo,
            )
        )
    for plan_id, extra in bind.execute(sa.select(_plans.c.id, _plans.c.extra)).all():
        extra = dict(extra or {})
        if not any(k in extra for k in _REGISTRATION_KEYS):
            continue
        scores = list(extra.pop("registration_scores", []) or [])
        margins = list(extra.pop("registration_margins", []) or [])
        left_out = {int(k) for k in extra.pop("walks_not_fused", []) or []}
        for k, score in enumerate(scores):
            bind.execute(
                _plan_walks.update()
                .where(_plan_walks.c.plan_id == plan_id, _plan_walks.c.position == k)
                .values(
                    registration_score=_float(score),
                    registration_margin=_float(margins[k]) if k < len(margins) else None,
                    fused=k not in left_out,
                )
            )
        bind.execute(_plans.update().where(_plans.c.id == plan_id).values(extra=extra))


def downgrade() -> None:
    """Revert this migration."""
    bind = op.get_bind()
    rows = bind.execute(
        sa.select(
            _walks.c.id,
            _walks.c.odometry,
            _walks.c.north_up,
            _walks.c.anchor_lon_deg,
            _walks.c.anchor_lat_deg,
        )
    ).all()
    for walk_id, odo, north_up, lon, lat in rows:
        odo = dict(odo or {})
        odo["north_up"] = bool(north_up)
        if lon is not None and lat is not None:
            odo["anchor_lon_deg"], odo["anchor_lat_deg"] = float(lon), float(lat)
        bind.execute(_walks.update().where(_walks.c.id == walk_id).values(odometry=odo))
    registered: dict[int, list[tuple[int, float | None, float | None, bool]]] = {}
    query = sa.select(
        _plan_walks.c.plan_id,
        _plan_walks.c.position,
        _plan_walks.c.registration_score,
        _plan_walks.c.registration_margin,
        _plan_walks.c.fused,
    ).where(_plan_walks.c.registration_score.is_not(None))
    for plan_id, position, score, margin, fused in bind.execute(query).all():
        registered.setdefault(plan_id, []).append((position, score, margin, bool(fused)))
    for plan_id, walks in registered.items():
        walks.sort()
        (extra,) = bind.execute(sa.select(_plans.c.extra).where(_plans.c.id == plan_id)).one()
        extra = dict(extra or {})
        extra["registration_scores"] = [s for _, s, _, _ in walks]
        extra["registration_margins"] = [m for _, _, m, _ in walks]
        extra["walks_not_fused"] = [p for p, _, _, f in walks if not f]
        bind.execute(_plans.update().where(_plans.c.id == plan_id).values(extra=extra))
    with op.batch_alter_table("plan_walks", schema=None) as batch_op:
        batch_op.drop_column("fused")
        batch_op.drop_column("registration_margin")
        batch_op.drop_column("registration_score")
    with op.batch_alter_table("walks", schema=None) as batch_op:
        batch_op.drop_column("anchor_lat_deg")
        batch_op.drop_column("anchor_lon_deg")
        batch_op.drop_column("north_up")
