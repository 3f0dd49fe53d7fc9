"""File plumbing shared by the recording readers and writers.

The suffix of a table file, the checks that a recording exists, reading bytes that may be gzipped,
and writing a file atomically (CSV with a header written by hand, or anything a callback writes).
"""

from __future__ import annotations

import gzip
import os
from collections.abc import Callable
from pathlib import Path
from typing import Literal

import pyarrow as pa
import pyarrow.csv as pa_csv

from w2m_core.errors import RecordingError, RecordingNotFoundError
from w2m_core.recordings._limits import DEFAULT_READ_LIMITS, gunzip_limited

_CSV_SUFFIXES = (".csv", ".csv.gz")
_PARQUET_SUFFIXES = (".parquet", ".pq")


def _kind_of(path: Path) -> Literal["csv", "parquet"] | None:
    """``"csv"`` or ``"parquet"`` from the file name's suffix (case-insensitive), None for others."""
    name = path.name.lower()
    if name.endswith(_CSV_SUFFIXES):
        return "csv"
    if name.endswith(_PARQUET_SUFFIXES):
        return "parquet"
    return None


def _check_file(path: Path, noun: str, article: str) -> None:
    """Raise unless ``path`` is an existing file; ``noun`` (with ``article``) names what was expected."""
    if not path.exists():
        raise RecordingNotFoundError(f"{path}: no such {noun}; check the path")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, expected {article} {noun}")


def _gunzip_if_needed(path: Path, raw: bytes | memoryview) -> bytes | memoryview:
    """``raw`` gunzipped when it starts with the gzip magic number; raises when a ``.gz`` file is not gzip.

    Decompression is streamed and stops at ``DEFAULT_READ_LIMITS.max_decompressed_bytes`` (a gzip
    bomb raises :class:`~w2m_core.recordings._limits.RecordingTooLargeError` there).
    """
    if raw[:2] == b"\x1f\x8b":
        return gunzip_limited(path, raw, DEFAULT_READ_LIMITS.max_decompressed_bytes)
    if path.name.lower().endswith(".gz") and raw:
        raise RecordingError(
            f"{path}: the name ends in .gz but the file is not gzipped; rename or re-compress it"
        )
    return raw


def read_maybe_gzipped(path: Path) -> bytes:
    """The bytes of a file, gunzipped when they start with the gzip magic number.

    Raises
    ------
    RecordingError
        The file cannot be read, is not valid gzip, or is named ``.gz`` without being gzipped.
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read the file ({exc})") from exc
    out = _gunzip_if_needed(path, raw)
    return out if isinstance(out, bytes) else bytes(out)


def _write_atomically(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write`` on a temporary name beside ``path``, then rename it into place; return ``path``."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write_csv(tmp: Path, table: pa.Table, head: bytes, gz: bool) -> None:
    """Write ``head`` and then the rows of ``table`` as CSV (no header row of Arrow's) to ``tmp``.

    Gzipped when ``gz``, with Python's gzip at level 6 (faster than Arrow's default level 9).
    """
    options = pa_csv.WriteOptions(include_header=False)
    if gz:
        with gzip.open(tmp, "wb", compresslevel=6) as fz:
            fz.write(head)
            pa_csv.write_csv(table, fz, options)
    else:
        with pa.output_stream(str(tmp)) as out:
            out.write(head)
            pa_csv.write_csv(table, out, options)
