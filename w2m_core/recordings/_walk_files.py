"""Walk (trajectory) files: CSV, gzipped CSV and Parquet with columns ``t_s, x_m, y_m``.

The format is a public interface (``docs/contracts.md``, "Walk (trajectory) CSV"):

- a header naming at least ``t_s``, ``x_m`` and ``y_m``, in any order; other columns are ignored;
- one row per sample; ``t_s`` in seconds on the recording's own clock, ``x_m, y_m`` in metres in a
  local planar frame;
- a georeferenced walk (a trajectory from GNSS or a geospatial AR session) may give ``lon_deg,
  lat_deg`` (WGS84 degrees) instead of ``x_m, y_m``: it is read into metres, x east and y north of its
  first position, and the report's :attr:`WalkReadReport.anchor` says where that origin lies
  (:mod:`w2m_core.geo`), so that several such walks of a room can be put in one frame before they are
  fused. A file with both pairs is read by ``x_m, y_m``;
- readers reject missing columns, non-numeric values, NaN/inf, fewer than two samples and time going
  backwards with a :class:`~w2m_core.errors.RecordingError` naming the file and the line (CSV) or row
  (Parquet); samples sharing a timestamp are merged into one at their mean position.


Parsing is vectorised (``pyarrow.csv`` / ``pyarrow.parquet`` and numpy); only when a check fails is the
offending row located, by bisection for unparsable numbers and by re-reading the file up to that row for
its line number. The readers are :func:`read_walk_csv` (:mod:`._walk_csv`) and
:func:`read_walk_parquet` (:mod:`._walk_parquet`), the writers in :mod:`._walk_write`; lon/lat columns
are converted in :mod:`._walk_geo`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal, overload

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _kind_of
from w2m_core.recordings._walk_csv import read_walk_csv
from w2m_core.recordings._walk_parquet import read_walk_parquet
from w2m_core.recordings._walk_schema import WalkReadReport
from w2m_core.recordings._walk_write import write_walk_csv, write_walk_parquet
from w2m_core.types import Walk

__all__ = ["read_walk", "write_walk"]

PathLike = str | os.PathLike[str]


@overload
def read_walk(path: PathLike, *, return_report: Literal[False] = ...) -> Walk: ...
@overload
def read_walk(path: PathLike, *, return_report: Literal[True]) -> tuple[Walk, WalkReadReport]: ...
@overload
def read_walk(path: PathLike, *, return_report: bool) -> Walk | tuple[Walk, WalkReadReport]: ...
def read_walk(path: PathLike, *, return_report: bool = False) -> Walk | tuple[Walk, WalkReadReport]:
    """Read a walk file, choosing the reader from the suffix (``.csv``, ``.csv.gz``, ``.parquet``).

    Parameters
    ----------
    path : the walk file.
    return_report : also return a :class:`WalkReadReport`.

    Returns
    -------
    walk : :class:`~w2m_core.types.Walk`; ``t_s`` (n,) seconds strictly increasing, ``xy_m`` (n, 2)
        metres in the file's frame.
    report : :class:`WalkReadReport`, only when ``return_report`` is true.

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Unsupported suffix, or the content breaks the walk-file contract (the message names the file
        and the line or row).
    """
    p = Path(path)
    kind = _kind_of(p)
    if kind is None:
        raise RecordingError(
            f"{p}: unsupported walk file suffix; use .csv, .csv.gz or .parquet "
            "(Android sensor logs have their own reader)"
        )
    if kind == "csv":
        return read_walk_csv(p, return_report=return_report)
    return read_walk_parquet(p, return_report=return_report)


def write_walk(walk: Walk, path: PathLike) -> Path:
    """Write a walk, choosing the writer from the suffix (``.csv``, ``.csv.gz``, ``.parquet``).

    ``walk`` and ``path`` are those of :func:`write_walk_csv` and :func:`write_walk_parquet`, one of
    which it calls; it returns the path written.

    Raises
    ------
    RecordingError
        Unsupported suffix.
    """
    p = Path(path)
    kind = _kind_of(p)
    if kind is None:
        raise RecordingError(f"{p}: unsupported walk file suffix; use .csv, .csv.gz or .parquet")
    if kind == "csv":
        return write_walk_csv(walk, p)
    return write_walk_parquet(walk, p)
