"""The walk2map IMU table: phone inertial recordings as CSV, gzipped CSV or Parquet.

A wide table, one row per sample time, that the export of any phone app can be converted to in a few
lines. It reads into the same :class:`~w2m_core.recordings.ImuLog` as an Android sensor log, so
:func:`~w2m_core.recordings.validate_imu`, :func:`~w2m_core.recordings.trim_imu` and
:func:`~w2m_core.odometry.pdr_walk` work on it unchanged.

Columns
-------
==========================================  ========  ===================================================
column                                      needed    meaning (units, frame)
==========================================  ========  ===================================================
``t_s``                                     yes       sample time, seconds (Unix time recommended)
``acc_x_mps2, acc_y_mps2, acc_z_mps2``      yes       accelerometer, m/s^2, device frame, gravity included
``gyr_x_radps, gyr_y_radps, gyr_z_radps``   yes       gyroscope, rad/s, device frame
``mag_x_uT, mag_y_uT, mag_z_uT``            group     magnetometer, microtesla, device frame
``q_x, q_y, q_z, q_w``                      group     orientation, unit quaternion, device -> world
==========================================  ========  ===================================================

Rules
-----
- Column names are exact and case-sensitive, in any order; spaces around a name are ignored. Every
  known column appears at most once. Other columns are allowed and ignored; they are listed in
  :attr:`ImuTableReport.extra_columns`.
- The two optional *groups* (``mag_*`` and ``q_*``) are given whole or left out: a table with some of
  a group's columns but not all is an error naming the missing ones. A group left out gives an empty
  :class:`~w2m_core.recordings.SensorSeries` (``values`` of shape (0, 3) or (0, 4)).
- Frames are Android's. Device frame: x to the right of the screen, y up along the screen, z out of
  the screen. The accelerometer is the specific force as Android reports it: about +9.81 m/s^2 on z
  for a phone lying face up (iOS reports -1 g there: multiply by -9.80665). The quaternion is a
  Hamilton quaternion, scalar last, that rotates device-frame vectors into the world frame, x east,
  y north, z up (``v_world = R(q) v_device``, as Android's ``TYPE_ROTATION_VECTOR``); ``q`` and
  ``-q`` are the same orientation.
- Required cells (``t_s``, ``acc_*``, ``gyr_*``) are finite numbers on every row.
- Optional-group cells of one row are either all filled with finite numbers (a sample of that sensor)
  or all empty (an empty CSV cell, ``nan``, or a Parquet null): sensors at lower rates leave them
  empty, and those rows are left out of that sensor's series. A row with a group partly filled, or
  with ``inf`` in it, is an error.
- A filled quaternion has a norm within :data:`QUAT_NORM_TOL` (0.01) of 1; it is renormalised on
  reading. (A scalar-first ``(w, x, y, z)`` quaternion is also of unit norm and cannot be caught:
  check the column order when converting.)
- ``t_s`` never decreases. Rows sharing a ``t_s`` are merged into one sample: the mean of each
  column over the rows (for an optional group, over the rows where it is filled; quaternions are
  first given the sign of the group's first one, and the mean is renormalised), as walk files merge
  duplicate timestamps. Merged rows are counted in :attr:`ImuTableReport.n_duplicates_merged`.
- ``|t_s|`` stays below :data:`MAX_ABS_T_S` (1e11 s, the year 5138): larger values are
  milliseconds or nanoseconds and are rejected with a hint.
- A table has at least two rows and two distinct times.

CSV (``.csv``, or gzipped ``.csv.gz``; gzip is recognised by its magic bytes): comma-separated, UTF-8
(a byte-order mark is allowed), LF or CRLF line ends, one header line naming the columns. Before the
header any number of comment lines starting with ``#`` and blank lines are allowed; comment lines of
the form ``# key: value`` (key of letters, digits, ``_ . -``) are kept in ``ImuLog.header``, except
the reserved keys ``start_time_s``, ``end_time_s`` (Unix seconds) and ``phone_model``, which fill the
:class:`~w2m_core.recordings.ImuLog` fields of those names. After the header, ``#`` lines are not
allowed (they are rows that fail to parse); blank lines are skipped. Numbers are anything Arrow
parses as a float64 (``1``, ``-2.5e-3``, ``nan``).

Parquet (``.parquet``, ``.pq``): the same columns, of any integer, float or decimal type or strings
holding numbers; ``t_s`` may be an Arrow timestamp (converted to Unix seconds). Nulls are empty
cells. The schema's key-value metadata plays the part of the CSV comment pairs.

Not in the table: waypoints and the uncalibrated sensors. The reader returns no waypoints and
``None`` uncalibrated series; :func:`write_imu_table` drops them.

Errors are :class:`~w2m_core.errors.RecordingError` (a missing file:
:class:`~w2m_core.errors.RecordingNotFoundError`) naming the file and the line (CSV, 1-based,
comment lines counted) or the data row (Parquet, 1-based). An accelerometer in g instead of m/s^2
reads fine and is caught by :func:`~w2m_core.recordings.validate_imu`.

:func:`sniff_recording_kind` tells the three recording layouts apart by their first lines: a walk
file, an IMU table, or an Android sensor log.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
import re
import zlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Literal, overload

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError, RecordingError, RecordingNotFoundError
from w2m_core.recordings._android import read_maybe_gzipped
from w2m_core.recordings._walk_files import WALK_COLUMNS, _column_to_float, _kind_of, _write_atomically
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints

__all__ = [
    "ACC_COLUMNS",
    "GYR_COLUMNS",
    "IMU_COLUMNS",
    "IMU_REQUIRED_COLUMNS",
    "IMU_TABLE_SUFFIXES",
    "MAG_COLUMNS",
    "MAX_ABS_T_S",
    "QUAT_COLUMNS",
    "QUAT_NORM_TOL",
    "RESERVED_HEADER_KEYS",
    "ImuTableReport",
    "is_imu_table",
    "read_imu_table",
    "sniff_recording_kind",
    "write_imu_table",
]

PathLike = str | os.PathLike[str]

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
_MAX_SNIFF_LINES = 10_000
_MAX_SNIFF_LINE_BYTES = 1 << 20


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


# --------------------------------------------------------------------------------------------------
# file access


def _check_file(path: Path) -> None:
    if not path.exists():
        raise RecordingNotFoundError(f"{path}: no such IMU table; check the path")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, expected an IMU table")


def _load_bytes(path: Path) -> bytes:
    _check_file(path)
    return read_maybe_gzipped(path)


def _comment_pair(text: str) -> tuple[str, str] | None:
    """``(key, value)`` of a ``# key: value`` comment line, or None for a free-form comment."""
    key, sep, value = text.lstrip("#").strip().partition(":")
    key = key.strip()
    if not sep or not _KEY.fullmatch(key):
        return None
    return key, value.strip()


def _header_fields(
    path: Path, pairs: list[tuple[str, str, str]]
) -> tuple[dict[str, str], float | None, float | None, str | None]:
    """Split ``(key, value, where)`` pairs into the header mapping and the reserved fields."""
    header: dict[str, str] = {}
    reserved: dict[str, tuple[str, str]] = {}
    for key, value, where in pairs:
        if key in RESERVED_HEADER_KEYS:
            reserved.setdefault(key, (value, where))
        else:
            header.setdefault(key, value)

    def time_s(key: str) -> float | None:
        if key not in reserved:
            return None
        value, where = reserved[key]
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if not np.isfinite(v):
            raise RecordingError(
                f"{path}{where}: {key} is {value!r}; expected Unix seconds, or drop the line"
            )
        return v

    model = reserved["phone_model"][0] if "phone_model" in reserved else None
    return header, time_s("start_time_s"), time_s("end_time_s"), model or None


# --------------------------------------------------------------------------------------------------
# columns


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
    doubled = [c for c in IMU_COLUMNS if names.count(c) > 1]
    if doubled:
        raise RecordingError(f"{path}{where}: column(s) {', '.join(doubled)} appear more than once; keep one")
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


def _to_float(
    path: Path, column: pa.ChunkedArray | pa.Array, name: str, where: Callable[[int], str], optional: bool
) -> NDArray[np.float64]:
    """One column as float64; in an optional column, nulls and empty strings become NaN."""
    arr = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_dictionary(arr.type):
        arr = arr.dictionary_decode()
    if optional:
        typ = arr.type
        if pa.types.is_null(typ):  # a Parquet column with no values at all
            return np.full(len(arr), np.nan)
        if pa.types.is_string(typ) or pa.types.is_large_string(typ):
            arr = pc.utf8_trim_whitespace(arr)
            arr = pc.if_else(pc.equal(pc.utf8_length(arr), 0), pa.scalar("nan", typ), arr)
            arr = pc.fill_null(arr, pa.scalar("nan", typ))
        elif (pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_decimal(typ)) and (
            arr.null_count
        ):
            arr = pc.fill_null(pc.cast(arr, pa.float64()), np.nan)
    return _column_to_float(path, arr, name, where)


def _finish(
    path: Path,
    columns: Mapping[str, NDArray[np.float64]],
    groups: tuple[_Group, ...],
    where: Callable[[int], str],
    meta: tuple[dict[str, str], float | None, float | None, str | None],
    n_lines: int,
    n_comment: int,
    n_blank: int,
    extra: tuple[str, ...],
    file_format: Literal["csv", "parquet"],
) -> tuple[ImuLog, ImuTableReport]:
    """Check the parsed columns against the schema and build the log."""
    t = columns["t_s"]
    n_rows = int(t.shape[0])
    for name in IMU_REQUIRED_COLUMNS:
        bad = ~np.isfinite(columns[name])
        if bad.any():
            k = int(np.argmax(bad))
            raise RecordingError(
                f"{path}{where(k)}: {name} is {columns[name][k]}; t_s, acc_* and gyr_* must be finite "
                "numbers on every row; drop or repair the row"
            )
    if n_rows < 2:
        raise RecordingError(f"{path}: {n_rows} row(s); an IMU table needs at least two")
    big = np.abs(t) >= MAX_ABS_T_S
    if big.any():
        k = int(np.argmax(big))
        raise RecordingError(
            f"{path}{where(k)}: t_s is {t[k]:.6g}, too large for seconds; divide milliseconds by 1e3 or "
            "nanoseconds by 1e9"
        )
    dt = np.diff(t)
    back = dt < 0
    if back.any():
        k = int(np.argmax(back)) + 1
        raise RecordingError(
            f"{path}{where(k)}: t_s goes backwards ({t[k]:.6f} after {t[k - 1]:.6f}); sort the rows by time"
        )

    filled: dict[str, NDArray[np.bool_]] = {}
    values: dict[str, NDArray[np.float64]] = {}
    for g in _GROUPS:
        if g not in groups and not g.required:
            continue
        v = np.stack([columns[c] for c in g.columns], axis=1)
        values[g.attribute] = v
        filled[g.attribute] = np.ones(n_rows, dtype=bool) if g.required else _filled_rows(path, g, v, where)

    starts = np.flatnonzero(np.r_[True, dt > 0])
    n_dup = n_rows - int(starts.shape[0])
    if starts.shape[0] < 2:
        raise RecordingError(
            f"{path}: all {n_rows} rows share one t_s ({t[0]:.6f}); an IMU table needs at least two distinct "
            "times"
        )
    group_id = np.cumsum(np.r_[0, dt > 0])
    series: dict[str, SensorSeries] = {}
    for g in _GROUPS:
        if g.attribute not in values:
            series[g.attribute] = SensorSeries.empty(len(g.columns))
            continue
        v, ok = values[g.attribute], filled[g.attribute]
        is_quat = g.attribute == "rotation_vector"
        series[g.attribute] = _merge(t[starts], group_id, v[ok], ok, is_quat, n_dup > 0)

    header, start_s, end_s, model = meta
    android_report = AndroidLogReport(
        path=path,
        n_lines=n_lines,
        rows_by_type=MappingProxyType(
            {
                g.android_type: int(np.count_nonzero(filled[g.attribute]))
                for g in _GROUPS
                if g.attribute in values
            }
        ),
        skipped_by_type=MappingProxyType({}),
        n_sorted_by_type=MappingProxyType({}),
        n_header_lines=n_comment,
        n_blank_lines=n_blank,
    )
    log = ImuLog(
        accelerometer=series["accelerometer"],
        gyroscope=series["gyroscope"],
        magnetometer=series["magnetometer"],
        rotation_vector=series["rotation_vector"],
        waypoints=Waypoints(np.zeros(0), np.zeros((0, 2))),
        report=android_report,
        start_time_s=start_s,
        end_time_s=end_s,
        phone_model=model,
        header=MappingProxyType(header),
    )
    report = ImuTableReport(
        path=path,
        file_format=file_format,
        n_rows=n_rows,
        n_samples=log.accelerometer.n_samples,
        n_duplicates_merged=n_dup,
        optional_groups=tuple(g.attribute for g in groups),
        n_empty_rows=MappingProxyType(
            {g.attribute: int(np.count_nonzero(~filled[g.attribute])) for g in groups}
        ),
        extra_columns=extra,
        n_comment_lines=n_comment,
    )
    return log, report


def _filled_rows(
    path: Path, g: _Group, v: NDArray[np.float64], where: Callable[[int], str]
) -> NDArray[np.bool_]:
    """(n_rows,) the rows where an optional group ``v`` (n_rows, k) is filled; checks the other rows are empty."""
    nan = np.isnan(v)
    inf = np.isinf(v)
    if inf.any():
        k, j = (int(i) for i in np.argwhere(inf)[0])
        raise RecordingError(
            f"{path}{where(k)}: {g.columns[j]} is {v[k, j]}; leave the group's cells empty when the "
            "sensor has no sample"
        )
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    if partial.any():
        k = int(np.argmax(partial))
        empty = [c for c, e in zip(g.columns, nan[k], strict=True) if e]
        full = [c for c, e in zip(g.columns, nan[k], strict=True) if not e]
        raise RecordingError(
            f"{path}{where(k)}: {', '.join(empty)} empty but {', '.join(full)} filled; a row fills "
            f"all of {','.join(g.columns)} or none"
        )
    ok = ~nan[:, 0]
    if g.columns == QUAT_COLUMNS:
        norm = np.ones(v.shape[0])
        norm[ok] = np.linalg.norm(v[ok], axis=1)
        off = np.abs(norm - 1.0) > QUAT_NORM_TOL
        if off.any():
            k = int(np.argmax(off))
            raise RecordingError(
                f"{path}{where(k)}: the quaternion q_x,q_y,q_z,q_w has norm {norm[k]:.4g}; expected a unit "
                f"quaternion (within {QUAT_NORM_TOL:g}), scalar last"
            )
    return ok


def _merge(
    t_unique: NDArray[np.float64],
    group_id: NDArray[np.int64],
    v: NDArray[np.float64],
    ok: NDArray[np.bool_],
    is_quat: bool,
    any_duplicates: bool,
) -> SensorSeries:
    """A sensor's filled rows ``v`` as a series, rows sharing a time merged at their mean.

    ``group_id`` (n_rows,) numbers the distinct times ``t_unique``; ``ok`` (n_rows,) marks the rows
    the sensor filled (``v`` holds those rows only).
    """
    gid = group_id[ok]
    if is_quat:
        v = v / np.linalg.norm(v, axis=1, keepdims=True)
    if not any_duplicates:
        return SensorSeries(t_unique[gid], v)
    n_groups = int(t_unique.shape[0])
    if is_quat and v.shape[0]:
        _, first = np.unique(gid, return_index=True)
        ref = np.empty((n_groups, v.shape[1]))
        ref[gid[first]] = v[first]
        v = np.where((np.einsum("nj,nj->n", v, ref[gid]) < 0)[:, None], -v, v)
    counts = np.bincount(gid, minlength=n_groups)
    sums = np.stack(
        [np.bincount(gid, weights=v[:, j], minlength=n_groups) for j in range(v.shape[1])], axis=1
    )
    has = counts > 0
    mean = sums[has] / counts[has, None]
    if is_quat:
        mean = mean / np.linalg.norm(mean, axis=1, keepdims=True)
    return SensorSeries(t_unique[has], mean.reshape(-1, v.shape[1]))


# --------------------------------------------------------------------------------------------------
# CSV


@dataclass(frozen=True, slots=True)
class _CsvText:
    """A CSV file split into its comment block and its table (header line first)."""

    body: bytes  # from the header line on
    n_before: int  # lines before the header line (comments and blank lines)
    n_lines: int
    n_comment: int
    n_blank: int
    pairs: list[tuple[str, str, str]]  # (key, value, " line k") of the ``# key: value`` comments


def _split_csv(path: Path, data: bytes) -> _CsvText:
    if data.startswith(_BOM):
        data = data[len(_BOM) :]
    n_lines = data.count(b"\n") + (1 if data and not data.endswith(b"\n") else 0)
    pos, k, n_comment, n_blank_head = 0, 0, 0, 0
    pairs: list[tuple[str, str, str]] = []
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        line = data[pos:end].rstrip(b"\r")
        if line.startswith(b"#"):
            n_comment += 1
            pair = _comment_pair(line.decode("utf-8", errors="replace"))
            if pair is not None:
                pairs.append((*pair, f" line {k + 1}"))
        elif not line.strip():
            n_blank_head += 1
        else:
            break
        k += 1
        pos = end + 1
    if pos >= len(data):
        raise RecordingError(
            f"{path}: no header line{f' after {n_comment} comment line(s)' if n_comment else ''}; an IMU "
            f"table starts with the header {_EXPECTED} and has at least two rows"
        )
    body = data[pos:]  # not empty: it starts with the header line
    buf = np.frombuffer(body, dtype=np.uint8)
    nl = np.flatnonzero(buf == 10)
    starts, ends = np.r_[0, nl + 1], np.r_[nl, buf.size]
    if body.endswith(b"\n"):  # no line after the final newline
        starts, ends = starts[:-1], ends[:-1]
    length = ends - starts
    blank = (length == 0) | ((length == 1) & (buf[np.maximum(ends - 1, 0)] == 13))
    return _CsvText(body, k, n_lines, n_comment, n_blank_head + int(np.count_nonzero(blank)), pairs)


def _records(text: str) -> Iterator[list[str]]:
    return csv.reader(io.StringIO(text, newline=""))


def _csv_header(path: Path, doc: _CsvText) -> list[str]:
    end = doc.body.find(b"\n")
    first = doc.body[: len(doc.body) if end < 0 else end].decode("utf-8", errors="replace")
    try:
        return next(iter(_records(first)), [])
    except csv.Error as exc:
        raise RecordingError(f"{path} line {doc.n_before + 1}: cannot read the header ({exc})") from exc


def _data_records(doc: _CsvText) -> list[tuple[int, int]] | None:
    """(line, number of fields) of every non-empty data record, or None if the text cannot be parsed."""
    out: list[tuple[int, int]] = []
    reader = csv.reader(io.StringIO(doc.body.decode("utf-8", errors="replace"), newline=""))
    try:
        for record in reader:
            if record:
                out.append((doc.n_before + reader.line_num, len(record)))
    except csv.Error:
        return None
    return out[1:]  # the first record is the header


def _read_csv_table(body: bytes, raw: Mapping[str, str], typ: pa.DataType) -> pa.Table:
    return pa_csv.read_csv(
        pa.py_buffer(body),
        read_options=pa_csv.ReadOptions(encoding="utf8"),
        parse_options=pa_csv.ParseOptions(newlines_in_values=True),
        convert_options=pa_csv.ConvertOptions(
            include_columns=list(raw.values()),
            column_types=dict.fromkeys(raw.values(), typ),
            null_values=[""],
            strings_can_be_null=True,
            quoted_strings_can_be_null=True,
        ),
    )


def _read_csv(path: Path) -> tuple[ImuLog, ImuTableReport]:
    doc = _split_csv(path, _load_bytes(path))
    raw_header = _csv_header(path, doc)
    names = [n.strip() for n in raw_header]
    groups, extra = _check_columns(path, names, f" line {doc.n_before + 1}")
    wanted = [*IMU_REQUIRED_COLUMNS, *(c for g in groups for c in g.columns)]
    raw = {c: raw_header[names.index(c)] for c in wanted}
    try:
        try:  # fast path: Arrow converts; any failure is located on the string path
            table = _read_csv_table(doc.body, raw, pa.float64())
        except pa.ArrowInvalid:
            clean = doc.body.decode("utf-8", errors="replace").encode()
            table = _read_csv_table(clean, raw, pa.string())
    except (pa.ArrowException, OSError, EOFError) as exc:
        records = _data_records(doc)
        for line, n_fields in records or ():
            if n_fields != len(raw_header):
                raise RecordingError(
                    f"{path} line {line}: {n_fields} value(s) but the header names {len(raw_header)} columns; "
                    "every row needs one value per column (is the line truncated?)"
                ) from exc
        msg = str(exc).replace("\n", " ").strip()[:300]
        raise RecordingError(f"{path}: not a valid IMU table CSV ({msg})") from exc
    by_raw = dict(zip(table.column_names, table.columns, strict=True))

    lines: list[list[tuple[int, int]] | None] = []

    def where(row: int) -> str:
        if not lines:
            lines.append(_data_records(doc))
        found = lines[0]
        if found is not None and 0 <= row < len(found):
            return f" line {found[row][0]}"
        return f" data row {row + 1}"

    optional = {c for g in groups for c in g.columns}
    columns = {c: _to_float(path, by_raw[raw[c]], c, where, c in optional) for c in wanted}
    meta = _header_fields(path, doc.pairs)
    return _finish(path, columns, groups, where, meta, doc.n_lines, doc.n_comment, doc.n_blank, extra, "csv")


# --------------------------------------------------------------------------------------------------
# Parquet


def _parquet_names(path: Path) -> tuple[list[str], dict[bytes, bytes]]:
    _check_file(path)
    if path.stat().st_size == 0:
        raise RecordingError(f"{path}: the file is empty; expected a Parquet table with {_EXPECTED}")
    try:
        schema = pq.read_schema(path)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: not a readable Parquet file ({exc})") from exc
    return list(schema.names), dict(schema.metadata or {})


def _read_parquet(path: Path) -> tuple[ImuLog, ImuTableReport]:
    names, metadata = _parquet_names(path)
    groups, extra = _check_columns(path, names, "")
    wanted = [*IMU_REQUIRED_COLUMNS, *(c for g in groups for c in g.columns)]
    try:
        table = pq.read_table(path, columns=wanted)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: cannot read the IMU columns ({exc})") from exc

    def where(row: int) -> str:
        return f" row {row + 1}"

    optional = {c for g in groups for c in g.columns}
    columns = {c: _to_float(path, table.column(c), c, where, c in optional) for c in wanted}
    pairs = []
    for k, v in metadata.items():
        key = k.decode("utf-8", errors="replace")
        if key.startswith("ARROW:") or key == "pandas":
            continue
        pairs.append((key, v.decode("utf-8", errors="replace"), f" metadata {key!r}"))
    meta = _header_fields(path, pairs)
    n = int(table.num_rows)
    return _finish(path, columns, groups, where, meta, n, 0, 0, extra, "parquet")


# --------------------------------------------------------------------------------------------------
# public API: reading


def _table_kind(path: Path) -> Literal["csv", "parquet"]:
    kind = _kind_of(path)
    if kind is None:
        raise RecordingError(f"{path}: unsupported IMU table suffix; use .csv, .csv.gz or .parquet")
    return kind


@overload
def read_imu_table(path: PathLike, *, return_report: Literal[False] = ...) -> ImuLog: ...
@overload
def read_imu_table(path: PathLike, *, return_report: Literal[True]) -> tuple[ImuLog, ImuTableReport]: ...
@overload
def read_imu_table(path: PathLike, *, return_report: bool) -> ImuLog | tuple[ImuLog, ImuTableReport]: ...
def read_imu_table(path: PathLike, *, return_report: bool = False) -> ImuLog | tuple[ImuLog, ImuTableReport]:
    r"""Read a walk2map IMU table, choosing the reader from the suffix (``.csv``, ``.csv.gz``, ``.parquet``).

    Parameters
    ----------
    path : the table (see the module docstring for the schema).
    return_report : also return an :class:`ImuTableReport`.

    Returns
    -------
    log : :class:`~w2m_core.recordings.ImuLog`: ``accelerometer`` and ``gyroscope`` (n, 3) at every
        distinct ``t_s`` (seconds); ``magnetometer`` (m, 3) microtesla and ``rotation_vector`` (k, 4)
        unit quaternions ``(x, y, z, w)`` at the rows that fill them (empty when the group is absent);
        no waypoints, no uncalibrated series; ``header`` from the ``# key: value`` comments (Parquet:
        the schema metadata). ``log.report`` counts rows per ``TYPE_...`` name, as for Android logs.
    report : :class:`ImuTableReport`, only when ``return_report`` is true.

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Unsupported suffix, or the content breaks the schema: missing or doubled columns, a partial
        optional group, ragged or truncated rows, non-numeric values, NaN/inf in required columns,
        time going backwards or in milliseconds, a quaternion far from unit norm, fewer than two rows.
        The message names the file and the line (CSV) or row (Parquet).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "imu.csv"
    >>> _ = p.write_text(
    ...     "# phone_model: Pixel 7\n"
    ...     "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps,q_x,q_y,q_z,q_w\n"
    ...     "0.00,0.1,0.2,9.8,0,0,0.01,0,0,0,1\n"
    ...     "0.02,0.0,0.1,9.7,0,0,0.02,,,,\n"
    ... )
    >>> log, report = read_imu_table(p, return_report=True)
    >>> log.accelerometer.values[:, 2].tolist(), log.rotation_vector.t_s.tolist(), log.phone_model
    ([9.8, 9.7], [0.0], 'Pixel 7')
    >>> log.magnetometer.values.shape, dict(report.n_empty_rows)
    ((0, 3), {'rotation_vector': 1})
    """
    p = Path(path)
    kind = _table_kind(p)
    log, report = _read_csv(p) if kind == "csv" else _read_parquet(p)
    return (log, report) if return_report else log


# --------------------------------------------------------------------------------------------------
# public API: writing


def _rows_of(t_rows: NDArray[np.float64], t_s: NDArray[np.float64]) -> NDArray[np.int64] | None:
    """The row of each event at times ``t_s`` among rows at times ``t_rows`` (both sorted), or None.

    Events sharing a time take consecutive rows of that time; None when some event has no row.
    """
    pos = np.searchsorted(t_rows, t_s, side="left")
    run_start = np.searchsorted(t_s, t_s, side="left")
    rows = pos + (np.arange(t_s.shape[0]) - run_start)
    if np.any(rows >= t_rows.shape[0]):
        return None
    if not np.array_equal(t_rows[rows], t_s):
        return None
    return np.asarray(rows, dtype=np.int64)


def _interp_at(
    t_rows: NDArray[np.float64], s: SensorSeries, is_quat: bool, hold: bool
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """A series linearly interpolated at ``t_rows``; outside its span held (``hold``) or left empty."""
    v = np.array(s.values, dtype=np.float64)
    if is_quat:  # sign-continuous, renormalised after interpolation
        flip = np.cumsum(np.r_[0, np.sum(v[1:] * v[:-1], axis=1) < 0]) % 2 == 1
        v[flip] *= -1.0
    out = np.stack([np.interp(t_rows, s.t_s, v[:, j]) for j in range(v.shape[1])], axis=1)
    if is_quat:
        out = out / np.linalg.norm(out, axis=1, keepdims=True)
    inside = np.ones(t_rows.shape[0], dtype=bool) if hold else (t_rows >= s.t_s[0]) & (t_rows <= s.t_s[-1])
    return out, inside


def _log_columns(
    log: ImuLog, resample: bool
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.bool_]]]:
    """The table's columns (values, and the filled rows of each optional column) of a log."""
    acc = log.accelerometer
    if acc.n_samples < 2:
        raise InvalidInputError(f"{log.path}: {acc.n_samples} accelerometer event(s); an IMU table needs two")
    t = acc.t_s
    big = np.abs(t) >= MAX_ABS_T_S
    if big.any():
        raise InvalidInputError(f"{log.path}: t_s reaches {float(t[big][0]):.6g}, too large for seconds")
    values: dict[str, NDArray[np.float64]] = {"t_s": t}
    filled: dict[str, NDArray[np.bool_]] = {}
    for g in _GROUPS:
        s: SensorSeries = getattr(log, g.attribute)
        if not np.all(np.isfinite(s.values)):
            raise InvalidInputError(f"{log.path}: the {g.attribute} has NaN or inf values; drop those events")
        if g.attribute == "accelerometer":
            v, ok = s.values, np.ones(t.shape[0], dtype=bool)
        elif s.n_samples == 0:
            if g.required:
                raise InvalidInputError(f"{log.path}: no {g.attribute} events; an IMU table needs them")
            continue
        else:
            rows = _rows_of(t, s.t_s)
            if rows is not None and (not g.required or rows.shape[0] == t.shape[0]):
                v = np.zeros((t.shape[0], len(g.columns)))
                v[rows] = s.values
                ok = np.zeros(t.shape[0], dtype=bool)
                ok[rows] = True
            elif resample:
                v, ok = _interp_at(t, s, g.attribute == "rotation_vector", hold=g.required)
            else:
                need = (
                    "one event at each accelerometer time" if g.required else "events at accelerometer times"
                )
                raise InvalidInputError(
                    f"{log.path}: the {g.attribute} events are not at the accelerometer times; the table has "
                    f"one row per accelerometer event and the {g.attribute} needs {need}: write with "
                    "resample=True to interpolate"
                )
        if g.attribute == "rotation_vector":
            norm = np.linalg.norm(v[ok], axis=1)
            if np.any(np.abs(norm - 1.0) > QUAT_NORM_TOL):
                raise InvalidInputError(f"{log.path}: rotation-vector quaternions are not of unit norm")
        for j, c in enumerate(g.columns):
            values[c] = v[:, j]
            if not g.required:
                filled[c] = ok
    return values, filled


def _arrow_table(
    values: Mapping[str, NDArray[np.float64]], filled: Mapping[str, NDArray[np.bool_]]
) -> pa.Table:
    # ``+ 0.0`` turns -0.0 into 0.0 so files do not show "-0"; empty cells are nulls.
    cols = {
        c: pa.array(values[c] + 0.0, pa.float64(), mask=~filled[c] if c in filled else None)
        for c in IMU_COLUMNS
        if c in values
    }
    return pa.table(cols)


def _header_pairs(log: ImuLog) -> list[tuple[str, str]]:
    pairs: list[tuple[str, str]] = []
    if log.phone_model:
        pairs.append(("phone_model", " ".join(log.phone_model.split())))
    for key, v in (("start_time_s", log.start_time_s), ("end_time_s", log.end_time_s)):
        if v is not None:
            pairs.append((key, repr(float(v))))
    for key, value in log.header.items():
        if _KEY.fullmatch(key) and key not in RESERVED_HEADER_KEYS:
            pairs.append((key, " ".join(str(value).split())))
    return pairs


def write_imu_table(log: ImuLog, path: PathLike, *, resample: bool = False) -> Path:
    """Write a log as a walk2map IMU table, choosing the format from the suffix (``.csv``, ``.csv.gz``, ``.parquet``).

    One row per accelerometer event. The gyroscope must have an event at every accelerometer time;
    magnetometer and rotation-vector events must fall on accelerometer times (their other rows are left
    empty), unless ``resample`` is true. Numbers are written with the shortest representation that
    reads back to the same float64, so a round trip is exact (quaternions are renormalised on reading,
    which may change their last bit). ``phone_model``, ``start_time_s``, ``end_time_s`` and the
    ``header`` pairs are written as ``# key: value`` comments (Parquet: schema metadata); waypoints
    and uncalibrated series are not written. The file is written to a temporary name and renamed into
    place.

    Parameters
    ----------
    log : the log; ``t_s`` seconds (``|t_s| < 1e11``), values in the units of the module docstring.
    path : the file to write; its folder must exist.
    resample : interpolate the other sensors linearly at the accelerometer times when they do not
        share them (the gyroscope is held at its first and last value outside its span; the optional
        sensors are left empty there; quaternions are interpolated sign-continuously and renormalised).

    Returns
    -------
    The path written.

    Raises
    ------
    RecordingError
        Unsupported suffix.
    InvalidInputError
        Fewer than two accelerometer events, no gyroscope events, non-finite values, times in
        milliseconds, quaternions far from unit norm, or sensors at other times without ``resample``.
    """
    p = Path(path)
    kind = _table_kind(p)
    values, filled = _log_columns(log, resample)
    table = _arrow_table(values, filled)
    pairs = _header_pairs(log)
    if kind == "parquet":
        meta = {k.encode(): v.encode() for k, v in pairs}
        return _write_atomically(p, lambda tmp: pq.write_table(table.replace_schema_metadata(meta), tmp))
    gz = p.name.lower().endswith(".gz")
    head = "".join(f"# {k}: {v}\n" for k, v in pairs) + ",".join(table.column_names) + "\n"

    def write(tmp: Path) -> None:
        options = pa_csv.WriteOptions(include_header=False)
        if gz:  # Python's gzip at level 6: several times faster than Arrow's default level 9
            with gzip.open(tmp, "wb", compresslevel=6) as fz:
                fz.write(head.encode())
                pa_csv.write_csv(table, fz, options)
        else:
            with pa.output_stream(str(tmp)) as out:
                out.write(head.encode())
                pa_csv.write_csv(table, out, options)

    return _write_atomically(p, write)


# --------------------------------------------------------------------------------------------------
# public API: telling recordings apart


def _scan_lines(fh: io.BufferedIOBase) -> tuple[str, int] | None:
    for k in range(_MAX_SNIFF_LINES):
        line = fh.readline(_MAX_SNIFF_LINE_BYTES)
        if not line:
            break
        if k == 0 and line.startswith(_BOM):
            line = line[len(_BOM) :]
        text = line.decode("utf-8", errors="replace").strip("\r\n")
        if text.strip() and not text.startswith("#"):
            return text, k + 1
    return None


def _first_text_line(path: Path) -> tuple[str, int]:
    """The first line that is neither blank nor a ``#`` comment, and its line number (1-based)."""
    try:
        with open(path, "rb") as raw:
            gz = raw.read(2) == b"\x1f\x8b"
            raw.seek(0)
            if gz:
                with gzip.GzipFile(fileobj=raw) as fz:
                    found = _scan_lines(fz)
            else:
                found = _scan_lines(raw)
    except (OSError, EOFError, zlib.error) as exc:
        raise RecordingError(f"{path}: cannot read the file ({exc}); is it a (gzipped) text file?") from exc
    if found is not None:
        return found
    raise RecordingError(
        f"{path}: no header line in the first lines; expected a walk file (t_s,x_m,y_m), an IMU table "
        f"({_EXPECTED}) or an Android sensor log (unix_ms<TAB>TYPE_...<TAB>values)"
    )


def _kind_of_names(path: Path, names: list[str], where: str) -> Literal["walk", "imu"]:
    if all(c in names for c in IMU_REQUIRED_COLUMNS):
        return "imu"
    if all(c in names for c in WALK_COLUMNS):
        return "walk"
    if any(c in names for c in IMU_COLUMNS if c != "t_s"):
        return "imu"  # its reader says what is missing
    raise RecordingError(
        f"{path}{where}: unrecognised header ({','.join(names)[:200] or 'nothing'}); expected a walk file "
        f"(t_s,x_m,y_m), an IMU table ({_EXPECTED}) or an Android sensor log "
        "(unix_ms<TAB>TYPE_...<TAB>values)"
    )


def sniff_recording_kind(path: PathLike) -> Literal["walk", "imu", "android"]:
    r"""Which kind of recording a file holds, from its first lines (or its Parquet schema) only.

    Parameters
    ----------
    path : a walk file, an IMU table or an Android sensor log, plain or gzipped, or a Parquet file.

    Returns
    -------
    ``"android"`` when the first line that is not blank or a ``#`` comment is
    ``unix_ms<TAB>TYPE_...``; otherwise, from the column names: ``"imu"`` when they include
    ``t_s, acc_*, gyr_*``, ``"walk"`` when they include ``t_s, x_m, y_m``, and ``"imu"`` again when
    they include some other IMU-table column (so that :func:`read_imu_table` names what is missing).

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Unreadable, empty, or a header that fits none of the three (the message names the expected
        columns).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "rec.csv"
    >>> _ = p.write_text("t_s,x_m,y_m\n0,0,0\n1,1,0\n")
    >>> sniff_recording_kind(p)
    'walk'
    """
    p = Path(path)
    _check_file(p)
    try:
        with open(p, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise RecordingError(f"{p}: cannot read the file ({exc})") from exc
    if magic == b"PAR1":
        names, _ = _parquet_names(p)
        return _kind_of_names(p, names, "")
    text, line = _first_text_line(p)
    fields = text.split("\t")
    if len(fields) >= 2 and fields[1].strip().startswith("TYPE_"):
        return "android"
    try:
        names = [n.strip() for n in next(iter(_records(text)), [])]
    except csv.Error as exc:
        raise RecordingError(f"{p} line {line}: cannot read the header ({exc})") from exc
    return _kind_of_names(p, names, f" line {line}")


def is_imu_table(path: PathLike) -> bool:
    """Whether a file is a walk2map IMU table: a table suffix and an IMU header (reads the header).

    Never raises: a missing or unreadable file is not an IMU table (its reader will say why).
    """
    name = os.fspath(path).lower()
    if not name.endswith(IMU_TABLE_SUFFIXES):
        return False
    try:
        return sniff_recording_kind(path) == "imu"
    except RecordingError:
        return False
