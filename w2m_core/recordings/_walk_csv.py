"""Reading walk CSV files (plain, or gzipped when the name ends in ``.gz``).

The columns are parsed by ``pyarrow.csv``, to float64 at once or, when that fails, as strings whose
bad cells are then located; line numbers are found by re-reading the file with Python's ``csv``
module up to that row, only for messages.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Literal, overload

import pyarrow as pa
import pyarrow.csv as pa_csv

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _check_file
from w2m_core.recordings._walk_finish import _finish
from w2m_core.recordings._walk_schema import WalkReadReport, _check_columns
from w2m_core.types import Walk

PathLike = str | os.PathLike[str]


def _open_text(path: Path) -> io.TextIOBase:
    """The file as UTF-8 text (a byte-order mark dropped), gunzipped when its name ends in ``.gz``."""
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
    """The first non-empty record: the header, as written."""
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


THREADED_PARSE_BYTES = 4 << 20
"""Files from this size on are parsed on pyarrow's threads; smaller ones (a room's walk is tens of
kB) on the calling thread, which is faster for them and wakes no threads beside planning workers."""


def _read_csv_columns(
    path: Path, raw: dict[str, str], typ: pa.DataType, columns: tuple[str, ...]
) -> pa.Table:
    """The walk ``columns`` (raw header names in ``raw``) of a CSV file, parsed as ``typ``."""
    gz = path.name.lower().endswith(".gz")
    threads = path.stat().st_size >= THREADED_PARSE_BYTES
    with pa.input_stream(str(path), compression="gzip" if gz else None) as src:
        return pa_csv.read_csv(
            src,
            read_options=pa_csv.ReadOptions(encoding="utf8", use_threads=threads),
            convert_options=pa_csv.ConvertOptions(
                include_columns=[raw[c] for c in columns],
                column_types={raw[c]: typ for c in columns},
                null_values=[],
                strings_can_be_null=False,
            ),
        )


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
    _check_file(p, "walk file", "a")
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
