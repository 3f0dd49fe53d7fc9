"""The columns of the walk2map IMU table, the report of a read, and the check of a header.

The schema itself (units, frames, rules) is described in :mod:`._imu_table`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from w2m_core.errors import RecordingError
from w2m_core.recordings._columns import _check_named_once
from w2m_core.recordings._file_io import _kind_of

ACC_COLUMNS: tuple[str, str, str] = ("acc_x_mps2", "acc_y_mps2", "acc_z_mps2")
"""Accelerometer columns, m/s^2, device frame, gravity included."""
GYR_COLUMNS: tuple[str, str, str] = ("gyr_x_radps", "gyr_y_radps", "gyr_z_radps")
"""Gyroscope columns, rad/s, device frame."""
MAG_COLUMNS: tuple[str, str, str] = ("mag_x_uT", "mag_y_uT", "mag_z_uT")
"""Magnetometer columns (optional group), microtesla, device frame."""
QUAT_COLUMNS: tuple[str, str, str, str] = ("q_x", "q_y", "q_z", "q_w")
"""Orientation quaternion columns (optional group), scalar last, device -> world (x east, y north, z up)."""
IMU_REQUIRED_COLUMNS: tuple[str, ...] = ("t_s", *ACC_COLUMNS, *GYR_COLUMNS)
"""The columns every IMU table has."""
IMU_COLUMNS: tuple[str, ...] = (*IMU_REQUIRED_COLUMNS, *MAG_COLUMNS, *QUAT_COLUMNS)
"""Every column the schema knows, in the order :func:`write_imu_table` writes them."""
IMU_TABLE_SUFFIXES: tuple[str, ...] = (".csv", ".csv.gz", ".parquet", ".pq")
"""File-name endings of IMU tables (shared with walk files: use :func:`sniff_recording_kind`)."""
QUAT_NORM_TOL = 0.01
"""Largest accepted ``| |q| - 1 |`` of a quaternion row."""
MAX_ABS_T_S = 1e11
"""Largest accepted ``|t_s|``, seconds; larger times are milliseconds or nanoseconds."""

RESERVED_HEADER_KEYS: tuple[str, str, str] = ("start_time_s", "end_time_s", "phone_model")
"""Comment / metadata keys that fill ``ImuLog`` fields instead of ``ImuLog.header``."""

_EXPECTED = (
    "t_s," + ",".join((*ACC_COLUMNS, *GYR_COLUMNS)) + " [,mag_x_uT,mag_y_uT,mag_z_uT] [,q_x,q_y,q_z,q_w]"
)
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")
_BOM = b"\xef\xbb\xbf"


@dataclass(frozen=True, slots=True)
class _Group:
    attribute: str  # ImuLog attribute
    columns: tuple[str, ...]
    required: bool
    android_type: str  # the matching TYPE_... name, for AndroidLogReport.rows_by_type


_GROUPS: tuple[_Group, ...] = (
    _Group("accelerometer", ACC_COLUMNS, True, "TYPE_ACCELEROMETER"),
    _Group("gyroscope", GYR_COLUMNS, True, "TYPE_GYROSCOPE"),
    _Group("magnetometer", MAG_COLUMNS, False, "TYPE_MAGNETIC_FIELD"),
    _Group("rotation_vector", QUAT_COLUMNS, False, "TYPE_ROTATION_VECTOR"),
)
_OPTIONAL = tuple(g for g in _GROUPS if not g.required)


@dataclass(frozen=True, slots=True)
class ImuTableReport:
    """What :func:`read_imu_table` found in a file.

    Attributes
    ----------
    path : the file read.
    file_format : ``"csv"`` (plain or gzipped) or ``"parquet"``.
    n_rows : data rows in the file.
    n_samples : samples in the returned accelerometer series (``n_rows - n_duplicates_merged``).
    n_duplicates_merged : rows merged into the row before because they shared its ``t_s``.
    optional_groups : the optional sensors present, among ``"magnetometer"`` and ``"rotation_vector"``.
    n_empty_rows : per optional sensor present, rows (before merging) where its cells were empty.
    extra_columns : columns the schema does not know, in file order; they were ignored.
    n_comment_lines : ``#`` lines before the CSV header (0 for Parquet).
    """

    path: Path
    file_format: Literal["csv", "parquet"]
    n_rows: int
    n_samples: int
    n_duplicates_merged: int
    optional_groups: tuple[str, ...]
    n_empty_rows: Mapping[str, int]
    extra_columns: tuple[str, ...]
    n_comment_lines: int


def _check_columns(path: Path, names: list[str], where: str) -> tuple[tuple[_Group, ...], tuple[str, ...]]:
    """Check the known columns of a header; return the optional groups present and the extra columns."""
    missing = [c for c in IMU_REQUIRED_COLUMNS if c not in names]
    if missing:
        lower = {n.lower(): n for n in names}
        near = [f"{lower[c.lower()]!r}" for c in missing if c.lower() in lower]
        hint = f" (names are case-sensitive: found {', '.join(near)})" if near else ""
        raise RecordingError(
            f"{path}{where}: missing column(s) {', '.join(missing)}{hint}; an IMU table's header is "
            f"{_EXPECTED} (found: {','.join(names)[:200] or 'nothing'})"
        )
    _check_named_once(path, names, IMU_COLUMNS, where)
    groups: list[_Group] = []
    for g in _OPTIONAL:
        have = [c for c in g.columns if c in names]
        if have and len(have) < len(g.columns):
            lacking = [c for c in g.columns if c not in names]
            raise RecordingError(
                f"{path}{where}: missing column(s) {', '.join(lacking)} of the {g.attribute} group "
                f"({','.join(g.columns)}); give the whole group or none of it"
            )
        if have:
            groups.append(g)
    extra = tuple(n for n in names if n not in IMU_COLUMNS)
    return tuple(groups), extra


def _table_kind(path: Path) -> Literal["csv", "parquet"]:
    """The format of an IMU table from its suffix; raises for other suffixes."""
    kind = _kind_of(path)
    if kind is None:
        raise RecordingError(f"{path}: unsupported IMU table suffix; use .csv, .csv.gz or .parquet")
    return kind
