"""Readers and writers of recordings: walk (trajectory) files and Android sensor logs.

See the contracts ("Walk (trajectory) CSV", "Android sensor log") for the file formats.
"""

from __future__ import annotations

from w2m_core.recordings._android import (
    AndroidLogReport,
    ImuLog,
    SensorSeries,
    Waypoints,
    is_android_log_path,
    read_android_log,
)
from w2m_core.recordings._trim import TrimParams, TrimReport, trim_imu, trim_walk
from w2m_core.recordings._validate import ValidationParams, ValidationReport, validate_imu, validate_walk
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
    "AndroidLogReport",
    "ImuLog",
    "RecordingNotFoundError",
    "SensorSeries",
    "TrimParams",
    "TrimReport",
    "ValidationParams",
    "ValidationReport",
    "WalkReadReport",
    "Waypoints",
    "is_android_log_path",
    "read_android_log",
    "read_walk",
    "read_walk_csv",
    "read_walk_parquet",
    "trim_imu",
    "trim_walk",
    "validate_imu",
    "validate_walk",
    "write_walk",
    "write_walk_csv",
    "write_walk_parquet",
]
