"""Writing an :class:`ImuLog` as a walk2map IMU table (CSV, gzipped CSV or Parquet).

One row per accelerometer event; the other sensors are placed on those rows (events at the same
times) or interpolated there (``resample=True``), optional groups left empty where they have no
sample.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.recordings._file_io import _write_atomically, _write_csv
from w2m_core.recordings._imu_header import _header_pairs
from w2m_core.recordings._imu_schema import _GROUPS, IMU_COLUMNS, MAX_ABS_T_S, QUAT_NORM_TOL, _table_kind
from w2m_core.types import ImuLog, SensorSeries

PathLike = str | os.PathLike[str]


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
    """The Arrow table of the columns, in the order of ``IMU_COLUMNS``."""
    # ``+ 0.0`` turns -0.0 into 0.0 so files do not show "-0"; empty cells are nulls.
    cols = {
        c: pa.array(values[c] + 0.0, pa.float64(), mask=~filled[c] if c in filled else None)
        for c in IMU_COLUMNS
        if c in values
    }
    return pa.table(cols)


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
    return _write_atomically(p, lambda tmp: _write_csv(tmp, table, head.encode(), gz))
