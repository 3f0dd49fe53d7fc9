"""Telling the three recording layouts apart by their first lines: walk file, IMU table, Android log."""

from __future__ import annotations

import csv
import gzip
import io
import os
import zlib
from pathlib import Path
from typing import Literal

from w2m_core.errors import RecordingError
from w2m_core.recordings._file_io import _check_file
from w2m_core.recordings._imu_csv import _records
from w2m_core.recordings._imu_parquet import _parquet_names
from w2m_core.recordings._imu_schema import (
    _BOM,
    _EXPECTED,
    IMU_COLUMNS,
    IMU_REQUIRED_COLUMNS,
    IMU_TABLE_SUFFIXES,
)
from w2m_core.recordings._walk_schema import WALK_COLUMNS

PathLike = str | os.PathLike[str]

_MAX_SNIFF_LINES = 10_000
_MAX_SNIFF_LINE_BYTES = 1 << 20


def _scan_lines(fh: io.BufferedIOBase) -> tuple[str, int] | None:
    """The first line of ``fh`` that is neither blank nor a ``#`` comment, and its number (1-based)."""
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
    """The kind of table whose header names the columns ``names``."""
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
    _check_file(p, "IMU table", "an")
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
