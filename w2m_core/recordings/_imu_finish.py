"""Parsed IMU-table columns to an :class:`ImuLog`: the schema's value rules and merged duplicate times.

Both table readers (CSV, Parquet) end here: the required columns are finite, ``t_s`` is in seconds
and never decreases, an optional group is filled whole or left empty on each row, quaternions are of
unit norm; rows that share a ``t_s`` become one sample at their mean.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Literal

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import RecordingError
from w2m_core.recordings._columns import _column_to_float, _time_steps
from w2m_core.recordings._imu_schema import (
    _GROUPS,
    IMU_REQUIRED_COLUMNS,
    MAX_ABS_T_S,
    QUAT_COLUMNS,
    QUAT_NORM_TOL,
    ImuTableReport,
    _Group,
)
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints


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
    dt = _time_steps(path, t, where, 6, "sort the rows by time")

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
