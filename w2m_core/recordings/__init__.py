"""Readers and writers of recordings: walk (trajectory) files.

See ``docs/contracts.md`` ("Walk (trajectory) CSV") for the file format.
"""

from __future__ import annotations

from w2m_core.recordings._walk_files import (
    WALK_COLUMNS,
    RecordingNotFoundError,
    WalkReadReport,
    read_walk,
    read_walk_csv,
    read_walk_parquet,
    write_walk,
    write_walk_csv,
    write_walk_parquet,
)

__all__ = [
    "WALK_COLUMNS",
    "RecordingNotFoundError",
    "WalkReadReport",
    "read_walk",
    "read_walk_csv",
    "read_walk_parquet",
    "write_walk",
    "write_walk_csv",
    "write_walk_parquet",
]
