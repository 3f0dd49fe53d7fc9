"""Exact run summaries: ``recordings.ingest_run``, the token of the ingest run that stored the row.

Two ingest runs over the same inbox at once each count only the recordings they stored themselves
(a retry of a run's own task finds its rows again and still counts them). Rows stored before this
migration have no token. Downgrading drops the column. Written 2026-12-22.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Apply this migration."""
    # a plain ALTER TABLE, as 0006: the analyst views read recordings
    op.add_column("recordings", sa.Column("ingest_run", sa.String(32), nullable=True))


def downgrade() -> None:
    """Revert this migration."""
    op.execute("ALTER TABLE recordings DROP COLUMN ingest_run")  # SQLite 3.35+ and PostgreSQL
