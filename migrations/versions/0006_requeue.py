"""Requeue: ``recordings.requeued_at``, set by ``w2m requeue`` on a quarantined recording.

A quarantined recording with ``requeued_at`` set is not "processed": the next ingest reads its file
from the inbox again and stores the outcome in the same row (accepted with its walk, or quarantined
with the new reason). Downgrading drops the column. Written 2026-12-22.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

import storage.columns

revision: str = "0006"
down_revision: str | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Apply this migration."""
    # a plain ALTER TABLE on both backends: SQLite's batch mode would rebuild the table, which the
    # analyst views (0004) read
    op.add_column(
        "recordings", sa.Column("requeued_at", storage.columns.UTCDateTime(timezone=True), nullable=True)
    )


def downgrade() -> None:
    """Revert this migration."""
    op.execute("ALTER TABLE recordings DROP COLUMN requeued_at")  # SQLite 3.35+ and PostgreSQL
