"""The most work one recording may cost: bytes after decompression, rows, duration, side-car JSON.

A recording over a limit is refused with a :class:`RecordingTooLargeError` that names the file, the
limit and what to do, *before* it is parsed: :func:`check_recording_limits` streams the file (gzip
decompressed a chunk at a time, stopping at the limit), so a gzip bomb costs at most
``max_decompressed_bytes`` of work and a few MiB of memory. :func:`check_walk_limits` checks the walk
read from it (its duration). The defaults (:data:`DEFAULT_READ_LIMITS`) and the reasons for them are
in docs/operations.md, "Limits and error classes".
"""

from __future__ import annotations

import gzip
import io
import os
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from w2m_core.errors import InvalidInputError, RecordingError
from w2m_core.types import Walk

__all__ = [
    "DEFAULT_READ_LIMITS",
    "ReadLimits",
    "RecordingTooLargeError",
    "check_recording_limits",
    "check_walk_limits",
    "gunzip_limited",
    "size_text",
]

_KIB = 1 << 10
_MIB = 1 << 20
_CHUNK_BYTES = 4 * _MIB
_SPLIT = "split the recording into shorter walks (one visit of the room each) and upload them again"


class RecordingTooLargeError(RecordingError):
    """A recording or its side-car is over one of the :class:`ReadLimits`; the message names the limit."""


@dataclass(frozen=True, slots=True)
class ReadLimits:
    """The most one input may hold; anything over a limit is quarantined with the limit's name.

    Attributes
    ----------
    max_decompressed_bytes : bytes of a recording after gunzipping (the file's size when plain).
        256 MiB: 2 million lines of a phone log are about 130 MiB, of an IMU table about 250 MiB.
    max_rows : lines of a text recording (header and comments included) or rows of a Parquet file.
        2 million: a walk file at 100 Hz for 4 hours has 1.44 million; a phone log of every sensor at
        50 Hz (about 350 lines/s) reaches it after about 95 minutes. Reading time grows with the rows;
        planning reads at most 20 000 samples of a walk (:data:`w2m_core.grid.MAX_PLAN_SAMPLES`).
    max_duration_s : seconds from the first to the last sample of the walk read from a recording.
        4 hours: a room is walked in minutes; longer recordings are several visits, or a phone left on.
    max_json_bytes : bytes of a side-car (``room.json``, ``<recording>.meta.json``); 64 KiB.
    max_json_depth : nesting of arrays and objects in a side-car; 32 (ours nest 1 deep).
    max_extent_m : the longer side of the walk's bounding box, metres; 200 m. A walk of a room spans
        metres to tens of metres (the planning grid holds 15 m); a walk wider than a large building
        is several rooms, or has an outlying sample (a position jump of kilometres, 1e308), which
        would otherwise cost planning time and memory in proportion to its extent.
    """

    max_decompressed_bytes: int = 256 * _MIB
    max_rows: int = 2_000_000
    max_duration_s: float = 4 * 3600.0
    max_json_bytes: int = 64 * _KIB
    max_json_depth: int = 32
    max_extent_m: float = 200.0

    def __post_init__(self) -> None:
        for name in (
            "max_decompressed_bytes",
            "max_rows",
            "max_duration_s",
            "max_json_bytes",
            "max_json_depth",
            "max_extent_m",
        ):
            value = getattr(self, name)
            if not value > 0:
                raise InvalidInputError(f"ReadLimits.{name}={value} must be positive")


DEFAULT_READ_LIMITS = ReadLimits()
"""The limits of the ingest flow unless it is given others."""


def size_text(n_bytes: int) -> str:
    """``n_bytes`` for people: ``"256 MiB"``, ``"64 KiB"``, ``"100 bytes"``.

    >>> size_text(256 << 20), size_text(65536), size_text(100)
    ('256 MiB', '64 KiB', '100 bytes')
    """
    for unit, size in (("GiB", 1 << 30), ("MiB", _MIB), ("KiB", _KIB)):
        if n_bytes >= size and n_bytes % size == 0:
            return f"{n_bytes // size} {unit}"
    if n_bytes >= _MIB:
        return f"{n_bytes / _MIB:.1f} MiB"
    return f"{n_bytes} bytes"


def _too_many_bytes(path: Path | str, limit: int) -> RecordingTooLargeError:
    return RecordingTooLargeError(
        f"{path}: decompresses to more than {size_text(limit)} (ReadLimits.max_decompressed_bytes); {_SPLIT}"
    )


def _too_many_rows(path: Path | str, limit: int) -> RecordingTooLargeError:
    return RecordingTooLargeError(
        f"{path}: more than {limit} rows (ReadLimits.max_rows; reading time grows with the rows); {_SPLIT}"
    )


def gunzip_limited(path: Path | str, raw: bytes | memoryview, max_bytes: int) -> bytes:
    """``raw`` (gzip, possibly several members) decompressed a chunk at a time, refused past ``max_bytes``.

    Raises
    ------
    RecordingTooLargeError
        It decompresses to more than ``max_bytes``; decompression stops there.
    RecordingError
        It is not valid gzip.
    """
    parts: list[bytes] = []
    n = 0
    try:
        with gzip.GzipFile(fileobj=io.BytesIO(raw)) as fz:
            while chunk := fz.read(_CHUNK_BYTES):
                n += len(chunk)
                if n > max_bytes:
                    raise _too_many_bytes(path, max_bytes)
                parts.append(chunk)
    except (OSError, EOFError, zlib.error) as exc:
        raise RecordingError(f"{path}: not a valid gzip file ({exc}); re-download or re-compress it") from exc
    return parts[0] if len(parts) == 1 else b"".join(parts)


def _check_parquet(path: Path, limits: ReadLimits) -> None:
    try:
        meta = pq.ParquetFile(path).metadata
    except (OSError, pa.ArrowException) as exc:
        raise RecordingError(f"{path}: not a readable Parquet file ({exc})") from exc
    if meta.num_rows > limits.max_rows:
        raise _too_many_rows(path, limits.max_rows)
    n_bytes = sum(meta.row_group(k).total_byte_size for k in range(meta.num_row_groups))
    if n_bytes > limits.max_decompressed_bytes:
        raise _too_many_bytes(path, limits.max_decompressed_bytes)


def _check_stream(path: Path, fh: io.BufferedIOBase | gzip.GzipFile, limits: ReadLimits) -> None:
    n_bytes = n_lines = 0
    last = b"\n"
    while chunk := fh.read(_CHUNK_BYTES):
        n_bytes += len(chunk)
        if n_bytes > limits.max_decompressed_bytes:
            raise _too_many_bytes(path, limits.max_decompressed_bytes)
        n_lines += chunk.count(b"\n")
        last = chunk[-1:]
        if n_lines > limits.max_rows:
            raise _too_many_rows(path, limits.max_rows)
    if last != b"\n" and n_lines + 1 > limits.max_rows:
        raise _too_many_rows(path, limits.max_rows)


def check_recording_limits(path: str | os.PathLike[str], limits: ReadLimits = DEFAULT_READ_LIMITS) -> None:
    r"""Refuse a recording over ``limits``, streaming it: never more than a chunk in memory.

    Parameters
    ----------
    path : any recording (walk file, IMU table, Android log; plain, gzipped, or Parquet).
    limits : the bytes after decompression and the rows (lines of a text file, header and comments
        included; rows of a Parquet file, from its footer).

    Raises
    ------
    RecordingTooLargeError
        Over a limit; the message names the file, the limit and what to do.
    RecordingError
        The file cannot be read, or is not valid gzip although it starts like gzip.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "walk.csv"
    >>> _ = p.write_text("t_s,x_m,y_m\n0,0,0\n1,1,0\n")
    >>> check_recording_limits(p, ReadLimits(max_rows=3))
    >>> check_recording_limits(p, ReadLimits(max_rows=2))
    Traceback (most recent call last):
    ...
    w2m_core.recordings._limits.RecordingTooLargeError: ...: more than 2 rows (ReadLimits.max_rows; ...
    """
    p = Path(path)
    try:
        with open(p, "rb") as raw:
            magic = raw.read(4)
            raw.seek(0)
            if magic == b"PAR1":
                _check_parquet(p, limits)
            elif magic[:2] == b"\x1f\x8b":
                with gzip.GzipFile(fileobj=raw) as fz:
                    _check_stream(p, fz, limits)
            else:
                _check_stream(p, raw, limits)
    except (EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise RecordingError(f"{p}: not a valid gzip file ({exc}); re-download or re-compress it") from exc
    except OSError as exc:
        raise RecordingError(f"{p}: cannot read the file ({exc})") from exc


def check_walk_limits(
    walk: Walk, path: str | os.PathLike[str], limits: ReadLimits = DEFAULT_READ_LIMITS
) -> None:
    """Refuse the walk read from ``path`` when it lasts longer than ``limits.max_duration_s`` or spans more than ``limits.max_extent_m``.

    Raises
    ------
    RecordingTooLargeError
        Too long, wider than ``max_extent_m``, or more samples than ``limits.max_rows``.
    """
    n = walk.t_s.shape[0]
    duration_s = float(walk.t_s[-1] - walk.t_s[0]) if n else 0.0
    if duration_s > limits.max_duration_s:
        raise RecordingTooLargeError(
            f"{os.fspath(path)}: the walk lasts {duration_s / 60:.1f} min, more than "
            f"{limits.max_duration_s / 60:g} min (ReadLimits.max_duration_s); {_SPLIT}"
        )
    if n > limits.max_rows:
        raise _too_many_rows(os.fspath(path), limits.max_rows)
    if n:
        with np.errstate(over="ignore", invalid="ignore"):
            box = walk.xy_m.max(axis=0) - walk.xy_m.min(axis=0)
        if not float(box.max()) <= limits.max_extent_m:
            raise RecordingTooLargeError(
                f"{os.fspath(path)}: the walk spans {box[0]:.4g} m x {box[1]:.4g} m, more than "
                f"{limits.max_extent_m:g} m (ReadLimits.max_extent_m): a walk of one room spans tens of "
                "metres; remove its outlying samples, or split it into single rooms"
            )
