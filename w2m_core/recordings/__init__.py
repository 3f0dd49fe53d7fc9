"""Readers and writers of recordings: walk (trajectory) files, Android sensor logs and IMU tables.

See the contracts ("Walk (trajectory) CSV", "Android sensor log") for the file formats.
"""

from __future__ import annotations

from w2m_core.errors import RecordingNotFoundError
from w2m_core.recordings._android import is_android_log_path, read_android_log
from w2m_core.recordings._imu_schema import IMU_COLUMNS, IMU_REQUIRED_COLUMNS, ImuTableReport
from w2m_core.recordings._imu_table import read_imu_table
from w2m_core.recordings._imu_write import write_imu_table
from w2m_core.recordings._limits import (
    DEFAULT_READ_LIMITS,
    ReadLimits,
    RecordingTooLargeError,
    check_recording_limits,
    check_walk_limits,
    size_text,
)
from w2m_core.recordings._sniff import is_imu_table, sniff_recording_kind
from w2m_core.recordings._trim import TrimParams, TrimReport, trim_imu, trim_walk
from w2m_core.recordings._validate import ValidationParams, ValidationReport, validate_imu, validate_walk
from w2m_core.recordings._walk_csv import read_walk_csv
from w2m_core.recordings._walk_files import read_walk, write_walk
from w2m_core.recordings._walk_parquet import read_walk_parquet
from w2m_core.recordings._walk_schema import GEO_WALK_COLUMNS, WALK_COLUMNS, WalkReadReport
from w2m_core.recordings._walk_write import write_walk_csv, write_walk_parquet
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints

__all__ = [
    "DEFAULT_READ_LIMITS",
    "GEO_WALK_COLUMNS",
    "IMU_COLUMNS",
    "IMU_REQUIRED_COLUMNS",
    "WALK_COLUMNS",
    "AndroidLogReport",
    "ImuLog",
    "ImuTableReport",
    "ReadLimits",
    "RecordingNotFoundError",
    "RecordingTooLargeError",
    "SensorSeries",
    "TrimParams",
    "TrimReport",
    "ValidationParams",
    "ValidationReport",
    "WalkReadReport",
    "Waypoints",
    "check_recording_limits",
    "check_walk_limits",
    "is_android_log_path",
    "is_imu_table",
    "read_android_log",
    "read_imu_table",
    "read_walk",
    "read_walk_csv",
    "read_walk_parquet",
    "size_text",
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
