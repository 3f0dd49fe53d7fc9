"""Reading walk Parquet files: the schema's names checked, then the three columns read and converted."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal, overload

import pyarrow as pa
import pyarrow.parquet as pq

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _check_file
from w2m_core.recordings._walk_finish import _finish
from w2m_core.recordings._walk_schema import WalkReadReport, _check_columns
from w2m_core.types import Walk

PathLike = str | os.PathLike[str]


@overload
def read_walk_parquet(path: PathLike, *, return_report: Literal[False] = ...) -> Walk: ...
@overload
def read_walk_parquet(path: PathLike, *, return_report: Literal[True]) -> tuple[Walk, WalkReadReport]: ...
@overload
def read_walk_parquet(path: PathLike, *, return_report: bool) -> Walk | tuple[Walk, WalkReadReport]: ...
def read_walk_parquet(path: PathLike, *, return_report: bool = False) -> Walk | tuple[Walk, WalkReadReport]:
    """Read a walk Parquet file with columns ``t_s``, ``x_m``, ``y_m`` (or ``t_s, lon_deg, lat_deg``).

    Columns may be integers, floats, or strings holding numbers; a ``t_s`` column of Arrow timestamps
    is converted to Unix seconds. Other columns are ignored and listed in the report. Rows sharing a
    timestamp are merged into one sample at their mean position, as in :func:`read_walk_csv`.

    Parameters
    ----------
    path : the Parquet file (``.parquet`` or ``.pq``).
    return_report : whether to return a :class:`WalkReadReport` as well.

    Returns
    -------
    walk : the :class:`~w2m_core.types.Walk`: ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres.
    report : the :class:`WalkReadReport` (with ``return_report`` only).

    Raises
    ------
    RecordingNotFoundError
        No file at ``path``.
    RecordingError
        Not a Parquet file, missing columns, non-numeric or missing values, NaN/inf, fewer than two
        samples, time going backwards. The message names the file and the row (1-based).
    """
    p = Path(path)
    _check_file(p, "walk file", "a")
    if p.stat().st_size == 0:
        raise RecordingError(f"{p}: the file is empty; expected a Parquet table with t_s, x_m, y_m")
    try:
        names = list(pq.read_schema(p).names)
    except (pa.ArrowInvalid, OSError) as exc:
        raise RecordingError(f"{p}: not a readable Parquet file ({exc})") from exc
    columns, extra = _check_columns(p, names, "")
    try:
        table = pq.read_table(p, columns=list(columns))
    except (pa.ArrowInvalid, OSError) as exc:
        raise RecordingError(f"{p}: cannot read the walk columns ({exc})") from exc

    def where(row: int) -> str:
        return f" row {row + 1}"

    return _finish(p, table, columns, extra, where, return_report)
