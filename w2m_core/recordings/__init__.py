"""Readers and writers of recordings: walk (trajectory) files, Android sensor logs and IMU tables.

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
from w2m_core.recordings._imu_table import (
    IMU_COLUMNS,
    IMU_REQUIRED_COLUMNS,
    ImuTableReport,
    is_imu_table,
    read_imu_table,
    sniff_recording_kind,
    write_imu_table,
)
from w2m_core.recordings._trim import TrimParams, TrimReport, trim_imu, trim_walk
from w2m_core.recordings._validate import ValidationParams, ValidationReport, validate_imu, validate_walk
from w2m_core.recordings._walk_files import (
    GEO_WALK_COLUMNS,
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
    "GEO_WALK_COLUMNS",
    "IMU_COLUMNS",
    "IMU_REQUIRED_COLUMNS",
    "WALK_COLUMNS",
    "AndroidLogReport",
    "ImuLog",
    "ImuTableReport",
    "RecordingNotFoundError",
    "SensorSeries",
    "TrimParams",
    "TrimReport",
    "ValidationParams",
    "ValidationReport",
    "WalkReadReport",
    "Waypoints",
    "is_android_log_path",
    "is_imu_table",
    "read_android_log",
    "read_imu_table",
    "read_walk",
    "read_walk_csv",
    "read_walk_parquet",
    "sniff_recording_kind",
    "trim_imu",
    "trim_walk",
    "validate_imu",
    "validate_walk",
    "write_imu_table",
    "write_walk",
    "write_walk_csv",
    "write_walk_parquet",
]
