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
its line number.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, overload

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
from numpy.typing import NDArray

from w2m_core.errors import RecordingError, RecordingNotFoundError
from w2m_core.geo import GeoAnchor, check_lonlat, lonlat_to_local_m
from w2m_core.types import Walk

__all__ = [
    "GEO_WALK_COLUMNS",
    "WALK_COLUMNS",
    "RecordingNotFoundError",
    "WalkReadReport",
    "read_walk",
    "read_walk_csv",
    "read_walk_parquet",
    "write_walk",
    "write_walk_csv",
    "write_walk_parquet",
]

WALK_COLUMNS: tuple[str, str, str] = ("t_s", "x_m", "y_m")
"""The required columns of a walk file, in the order writers use."""
GEO_WALK_COLUMNS: tuple[str, str, str] = ("t_s", "lon_deg", "lat_deg")
"""The columns of a georeferenced walk file (WGS84 degrees instead of local metres)."""

_CSV_SUFFIXES = (".csv", ".csv.gz")
_PARQUET_SUFFIXES = (".parquet", ".pq")

PathLike = str | os.PathLike[str]


@dataclass(frozen=True, slots=True)
class WalkReadReport:
    """What a walk reader found in a file.

    Attributes
    ----------
    path : the file read.
    n_rows : data rows in the file.
    n_samples : samples in the returned walk (``n_rows - n_duplicates_merged``).
    n_duplicates_merged : rows dropped because they shared their timestamp with the row before;
        each group of equal timestamps became one sample at the group's mean position.
    extra_columns : columns other than the three read, in file order; they were ignored.
    anchor : for a file of ``lon_deg, lat_deg``, the WGS84 position of the walk frame's origin (its
        first sample); the frame has x east and y north. ``None`` for local metres.
    """

    path: Path
    n_rows: int
    n_samples: int
    n_duplicates_merged: int
    extra_columns: tuple[str, ...]
    anchor: GeoAnchor | None = None


# --------------------------------------------------------------------------------------------------
# dispatch


def _kind_of(path: Path) -> Literal["csv", "parquet"] | None:
    name = path.name.lower()
    if name.endswith(_CSV_SUFFIXES):
        return "csv"
    if name.endswith(_PARQUET_SUFFIXES):
        return "parquet"
    return None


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

    Returns
    -------
    The path written.
    """
    p = Path(path)
    kind = _kind_of(p)
    if kind is None:
        raise RecordingError(f"{p}: unsupported walk file suffix; use .csv, .csv.gz or .parquet")
    if kind == "csv":
        return write_walk_csv(walk, p)
    return write_walk_parquet(walk, p)


# --------------------------------------------------------------------------------------------------
# CSV


def _check_file(path: Path) -> None:
    if not path.exists():
        raise RecordingNotFoundError(f"{path}: no such walk file; check the path")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, expected a walk file")


def _open_text(path: Path) -> io.TextIOBase:
    if path.name.lower().endswith(".gz"):
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8-sig", newline="")
    return io.TextIOWrapper(open(path, "rb"), encoding="utf-8-sig", newline="")


def _csv_records(path: Path) -> Iterator[tuple[int, list[str]]]:
    """Non-empty CSV records with the line number they end on (1-based), header included."""
    with _open_text(path) as fh:
        reader = csv.reader(fh)
        for record in reader:
            if record:
                yield reader.line_num, record


def _read_csv_header(path: Path) -> list[str]:
    try:
        for _, record in _csv_records(path):
            return record
    except (OSError, EOFError, UnicodeDecodeError, csv.Error) as exc:
        raise RecordingError(f"{path}: cannot read the header ({exc}); is it a (gzipped) CSV file?") from exc
    raise RecordingError(f"{path}: the file is empty; expected a header t_s,x_m,y_m and at least two rows")


def _line_of_data_row(path: Path, row: int) -> int | None:
    """The line number (1-based) on which 0-based data row ``row`` ends, or None if unknown."""
    try:
        for k, (line, _) in enumerate(_csv_records(path)):
            if k == row + 1:  # record 0 is the header
                return line
    except (OSError, EOFError, UnicodeDecodeError, csv.Error):
        return None
    return None


def _first_ragged_record(path: Path, n_fields: int) -> tuple[int, int] | None:
    """(line, number of fields) of the first data record whose width differs from the header's."""
    try:
        for k, (line, record) in enumerate(_csv_records(path)):
            if k > 0 and len(record) != n_fields:
                return line, len(record)
    except (OSError, EOFError, UnicodeDecodeError, csv.Error):
        return None
    return None


def _read_csv_columns(
    path: Path, raw: dict[str, str], typ: pa.DataType, columns: tuple[str, ...]
) -> pa.Table:
    """The walk ``columns`` (raw header names in ``raw``) of a CSV file, parsed as ``typ``."""
    gz = path.name.lower().endswith(".gz")
    with pa.input_stream(str(path), compression="gzip" if gz else None) as src:
        return pa_csv.read_csv(
            src,
            read_options=pa_csv.ReadOptions(encoding="utf8"),
            convert_options=pa_csv.ConvertOptions(
                include_columns=[raw[c] for c in columns],
                column_types={raw[c]: typ for c in columns},
                null_values=[],
                strings_can_be_null=False,
            ),
        )


def _check_columns(path: Path, names: list[str], where: str) -> tuple[tuple[str, str, str], tuple[str, ...]]:
    """The three columns to read (local metres, else lon/lat) and the extra columns.

    Raises
    ------
    RecordingError
        A required column is missing or appears twice.
    """
    columns = WALK_COLUMNS
    if not {"x_m", "y_m"} <= set(names) and {"lon_deg", "lat_deg"} <= set(names):
        columns = GEO_WALK_COLUMNS
    missing = [c for c in columns if c not in names]
    if missing:
        raise RecordingError(
            f"{path}{where}: missing column(s) {', '.join(missing)}; the header must name "
            f"t_s,x_m,y_m (or t_s,lon_deg,lat_deg for a georeferenced walk; found: {','.join(names) or 'nothing'})"
        )
    doubled = [c for c in columns if names.count(c) > 1]
    if doubled:
        raise RecordingError(f"{path}{where}: column(s) {', '.join(doubled)} appear more than once; keep one")
    return columns, tuple(n for n in names if n not in columns)


@overload
def read_walk_csv(path: PathLike, *, return_report: Literal[False] = ...) -> Walk: ...
@overload
def read_walk_csv(path: PathLike, *, return_report: Literal[True]) -> tuple[Walk, WalkReadReport]: ...
@overload
def read_walk_csv(path: PathLike, *, return_report: bool) -> Walk | tuple[Walk, WalkReadReport]: ...
def read_walk_csv(path: PathLike, *, return_report: bool = False) -> Walk | tuple[Walk, WalkReadReport]:
    r"""Read a walk CSV (plain, or gzipped when the name ends in ``.gz``).

    The header must name ``t_s``, ``x_m`` and ``y_m`` (any order, surrounding spaces ignored), or
    ``t_s``, ``lon_deg`` and ``lat_deg`` for a georeferenced walk (module docstring); other columns
    are ignored and listed in the report. Values may carry surrounding spaces. Empty lines are
    skipped. Rows sharing a timestamp are merged into one sample at their mean position.

    Parameters
    ----------
    path : the CSV file.
    return_report : also return a :class:`WalkReadReport`.

    Returns
    -------
    walk : :class:`~w2m_core.types.Walk` with ``t_s`` (n,) seconds and ``xy_m`` (n, 2) metres.
    report : :class:`WalkReadReport`, only when ``return_report`` is true.

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Empty file, missing columns, ragged rows, non-numeric values, NaN/inf, a position that is not
        lon/lat degrees, fewer than two samples, time going backwards. The message names the file and
        the line (the header is line 1).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "walk.csv"
    >>> _ = p.write_text("t_s,x_m,y_m,note\n0,0,0,a\n1,1,0,b\n1,1,2,c\n")
    >>> walk, report = read_walk_csv(p, return_report=True)
    >>> walk.xy_m.tolist(), report.n_duplicates_merged, report.extra_columns
    ([[0.0, 0.0], [1.0, 1.0]], 1, ('note',))
    """
    p = Path(path)
    _check_file(p)
    raw_header = _read_csv_header(p)
    header = [name.strip() for name in raw_header]
    columns, extra = _check_columns(p, header, " line 1")
    raw = {name: raw_header[header.index(name)] for name in columns}
    try:
        try:  # fast path: let the CSV parser convert; any failure is located on the string path
            table = _read_csv_columns(p, raw, pa.float64(), columns)
        except pa.ArrowInvalid:
            table = _read_csv_columns(p, raw, pa.string(), columns)
    except (pa.ArrowInvalid, pa.ArrowKeyError, OSError, EOFError) as exc:
        ragged = _first_ragged_record(p, len(header))
        if ragged is not None:
            line, n_fields = ragged
            raise RecordingError(
                f"{p} line {line}: {n_fields} value(s) but the header names {len(header)} columns; "
                "every row needs one value per column"
            ) from exc
        msg = str(exc).replace("\n", " ").strip()
        raise RecordingError(f"{p}: not a valid walk CSV ({msg})") from exc

    def where(row: int) -> str:
        line = _line_of_data_row(p, row)
        return f" line {line}" if line is not None else f" data row {row + 1}"

    table = table.rename_columns([header[raw_header.index(n)] for n in table.column_names])
    return _finish(p, table, columns, extra, where, return_report)


def _write_atomically(path: Path, write: Callable[[Path], None]) -> Path:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _walk_table(walk: Walk) -> pa.Table:
    # ``+ 0.0`` turns -0.0 into 0.0 so files do not show "-0".
    return pa.table(
        {
            "t_s": pa.array(walk.t_s + 0.0, pa.float64()),
            "x_m": pa.array(walk.xy_m[:, 0] + 0.0, pa.float64()),
            "y_m": pa.array(walk.xy_m[:, 1] + 0.0, pa.float64()),
        }
    )


def write_walk_csv(walk: Walk, path: PathLike) -> Path:
    """Write a walk CSV with header ``t_s,x_m,y_m`` (gzipped when the name ends in ``.gz``).

    Numbers are written with the shortest representation that reads back to the same float64, so a
    write/read round trip is exact. The file is written to a temporary name and renamed into place.

    Parameters
    ----------
    walk : the walk; ``t_s`` (n,) seconds, ``xy_m`` (n, 2) metres.
    path : the file to write; its folder must exist.

    Returns
    -------
    The path written.
    """
    p = Path(path)
    table = _walk_table(walk)
    gz = p.name.lower().endswith(".gz")

    def write(tmp: Path) -> None:
        header = (",".join(WALK_COLUMNS) + "\n").encode()
        options = pa_csv.WriteOptions(include_header=False)
        if gz:  # Python's gzip at level 6: several times faster than Arrow's default level 9
            with gzip.open(tmp, "wb", compresslevel=6) as fz:
                fz.write(header)
                pa_csv.write_csv(table, fz, options)
        else:
            with pa.output_stream(str(tmp)) as out:
                out.write(header)
                pa_csv.write_csv(table, out, options)

    return _write_atomically(p, write)


# --------------------------------------------------------------------------------------------------
# Parquet


@overload
def read_walk_parquet(path: PathLike, *, return_report: Literal[False] = ...) -> Walk: ...
@overload
def read_walk_parquet(path: PathLike, *, return_report: Literal[True]) -> tuple[Walk, WalkReadReport]: ...
@overload
def read_walk_parquet(path: PathLike, *, return_report: bool) -> Walk | tuple[Walk, WalkReadReport]: ...
def read_walk_parquet(path: PathLike, *, return_report: bool = False) -> Walk | tuple[Walk, WalkReadReport]:
    """Read a walk Parquet file with columns ``t_s``, ``x_m``, ``y_m`` (or ``t_s, lon_deg, lat_deg``).

    Columns may be integers, floats, or strings holding numbers; a ``t_s`` column of Arrow timestamps
    is converted to Unix seconds. Other columns are ignored and listed in the report.

    Parameters
    ----------
    path : the Parquet file.
    return_report : also return a :class:`WalkReadReport`.

    Returns
    -------
    walk : :class:`~w2m_core.types.Walk` with ``t_s`` (n,) seconds and ``xy_m`` (n, 2) metres.
    report : :class:`WalkReadReport`, only when ``return_report`` is true.

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Not a Parquet file, missing columns, non-numeric or missing values, NaN/inf, fewer than two
        samples, time going backwards. The message names the file and the row (1-based).
    """
    p = Path(path)
    _check_file(p)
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


def write_walk_parquet(walk: Walk, path: PathLike) -> Path:
    """Write a walk as a Parquet table with float64 columns ``t_s, x_m, y_m``.

    Returns
    -------
    The path written.
    """
    p = Path(path)
    table = _walk_table(walk)
    return _write_atomically(p, lambda tmp: pq.write_table(table, tmp))


# --------------------------------------------------------------------------------------------------
# shared checks


def _first_unparsable(arr: pa.Array) -> int:
    """Index of the first string that does not cast to float64 (bisection, O(n log n))."""
    lo, hi = 0, len(arr)  # arr[:lo] casts, arr[:hi] does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            pc.cast(arr.slice(0, mid), pa.float64())
            lo = mid
        except pa.ArrowInvalid:
            hi = mid
    return hi - 1


def _column_to_float(
    path: Path, column: pa.ChunkedArray, name: str, where: Callable[[int], str]
) -> NDArray[np.float64]:
    arr = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if arr.null_count:
        k = int(np.argmax(arr.is_null().to_numpy(zero_copy_only=False)))
        raise RecordingError(f"{path}{where(k)}: {name} is missing; drop the row or fill it in")
    typ = arr.type
    if pa.types.is_string(typ) or pa.types.is_large_string(typ):
        arr = pc.utf8_trim_whitespace(arr)
        try:
            out = pc.cast(arr, pa.float64())
        except pa.ArrowInvalid:
            k = _first_unparsable(arr)
            raise RecordingError(
                f"{path}{where(k)}: {name} is {arr[k].as_py()!r}, not a number; fix or drop the row"
            ) from None
    elif pa.types.is_timestamp(typ) and name == "t_s":
        unit_s = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[typ.unit]
        ticks = pc.cast(arr, pa.int64()).to_numpy(zero_copy_only=False)
        return np.asarray(ticks, dtype=np.float64) * unit_s
    elif pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_decimal(typ):
        out = pc.cast(arr, pa.float64())
    else:
        raise RecordingError(f"{path}: column {name} has type {typ}; expected numbers")
    return np.asarray(out.to_numpy(zero_copy_only=False), dtype=np.float64)


def _finish(
    path: Path,
    table: pa.Table,
    columns: tuple[str, str, str],
    extra: tuple[str, ...],
    where: Callable[[int], str],
    return_report: bool,
) -> Walk | tuple[Walk, WalkReadReport]:
    t, x, y = (_column_to_float(path, table.column(c), c, where) for c in columns)
    n_rows = int(t.shape[0])
    for name, a in zip(columns, (t, x, y), strict=True):
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.argmax(bad))
            raise RecordingError(f"{path}{where(k)}: {name} is {a[k]}; drop or interpolate that sample")
    anchor = None
    if columns == GEO_WALK_COLUMNS:
        k_bad = check_lonlat(x, y)
        if k_bad is not None:
            raise RecordingError(
                f"{path}{where(k_bad)}: (lon_deg, lat_deg) = ({x[k_bad]}, {y[k_bad]}) is not a WGS84 "
                "longitude in [-180, 180] and latitude in (-90, 90); are the columns swapped, or in radians?"
            )
        anchor = GeoAnchor(float(x[0]), float(y[0]))
        x, y = lonlat_to_local_m(anchor, x, y).T
    if n_rows < 2:
        raise RecordingError(f"{path}: {n_rows} sample(s); a walk needs at least two")
    dt = np.diff(t)
    back = dt < 0
    if back.any():
        k = int(np.argmax(back)) + 1
        raise RecordingError(
            f"{path}{where(k)}: t_s goes backwards ({t[k]:.3f} after {t[k - 1]:.3f}); "
            "sort the file or split the walk"
        )
    xy = np.stack([x, y], axis=1)
    starts = np.flatnonzero(np.r_[True, dt > 0])
    n_dup = n_rows - int(starts.shape[0])
    if n_dup:
        counts = np.diff(np.r_[starts, n_rows]).astype(np.float64)
        xy = np.add.reduceat(xy, starts, axis=0) / counts[:, None]
        t = t[starts]
    if t.shape[0] < 2:
        raise RecordingError(
            f"{path}: all {n_rows} rows share one timestamp ({t[0]:.3f}); a walk needs at least two "
            "distinct times"
        )
    walk = Walk(t, xy)
    if not return_report:
        return walk
    return walk, WalkReadReport(path, n_rows, walk.n_samples, n_dup, extra, anchor)
