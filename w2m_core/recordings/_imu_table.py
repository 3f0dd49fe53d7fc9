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
``None`` uncalibrated series; :func:`~w2m_core.recordings.write_imu_table` drops them.

Errors are :class:`~w2m_core.errors.RecordingError` (a missing file:
:class:`~w2m_core.errors.RecordingNotFoundError`) naming the file and the line (CSV, 1-based,
comment lines counted) or the data row (Parquet, 1-based). An accelerometer in g instead of m/s^2
reads fine and is caught by :func:`~w2m_core.recordings.validate_imu`.

:func:`~w2m_core.recordings.sniff_recording_kind` (:mod:`._sniff`) tells the three recording
layouts apart by their first lines: a walk file, an IMU table, or an Android sensor log. The
modules of this reader: :mod:`._imu_schema` (columns), :mod:`._imu_csv` and :mod:`._imu_parquet`
(parsing), :mod:`._imu_finish` (the value rules, merging), :mod:`._imu_write` (writing).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal, overload

from w2m_core.recordings._imu_csv import _read_csv
from w2m_core.recordings._imu_parquet import _read_parquet
from w2m_core.recordings._imu_schema import ImuTableReport, _table_kind
from w2m_core.types import ImuLog

__all__ = ["read_imu_table"]

PathLike = str | os.PathLike[str]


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
