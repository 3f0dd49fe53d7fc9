"""Erasure tombstones: the recordings and contributors ``w2m forget`` erased, so ingest never takes them again.

- ``erased_recordings``: the sha256 of each erased recording's bytes (no personal data);
- ``erased_contributors``: the pseudonymous id (keyed hash) of each erased contributor.

Downgrading drops both tables (and with them the memory of what was erased: the next ingest of an
inbox that still holds those files takes them in again). Written 2026-12-22.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

import storage.columns

revision: str = "0005"
down_revision: str | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Apply this migration."""
    op.create_table(
        "erased_recordings",
        sa.Column("sha256", sa.String(length=64), nullable=False),
        sa.Column("erased_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("sha256", name=op.f("pk_erased_recordings")),
    )
    op.create_table(
        "erased_contributors",
        sa.Column("contributor_id", sa.String(length=64), nullable=False),
        sa.Column("erased_at", storage.columns.UTCDateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("contributor_id", name=op.f("pk_erased_contributors")),
    )


def downgrade() -> None:
    """Revert this migration."""
    op.drop_table("erased_contributors")
    op.drop_table("erased_recordings")
