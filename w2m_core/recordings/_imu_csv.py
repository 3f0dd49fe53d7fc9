"""Reading IMU tables from CSV (plain or gzipped): comment block, header, Arrow parse, located errors.

The comment lines and blank lines before the header are split off by hand (their ``# key: value``
pairs are kept); the table from the header on is parsed by ``pyarrow.csv``, to float64 at once, or,
when that fails, as strings whose bad cells are then located. Line numbers (1-based, comment lines
counted) are found by re-reading the text with Python's ``csv`` module, only for messages.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _check_file, read_maybe_gzipped
from w2m_core.recordings._imu_finish import _finish, _to_float
from w2m_core.recordings._imu_header import _comment_pair, _header_fields
from w2m_core.recordings._imu_schema import (
    _BOM,
    _EXPECTED,
    IMU_REQUIRED_COLUMNS,
    ImuTableReport,
    _check_columns,
)
from w2m_core.types import ImuLog


def _load_bytes(path: Path) -> bytes:
    """The bytes of an IMU table, gunzipped when gzipped; raises for a missing file or a directory."""
    _check_file(path, "IMU table", "an")
    return read_maybe_gzipped(path)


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
    """Split the (gunzipped) bytes of a CSV table into its comment block and its table."""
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
    """The CSV records of ``text``."""
    return csv.reader(io.StringIO(text, newline=""))


def _csv_header(path: Path, doc: _CsvText) -> list[str]:
    """The fields of the header line, as written."""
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
    """The columns ``raw`` (header names as written) of the table ``body``, parsed as ``typ``."""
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
    """The log and report of a CSV IMU table."""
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
