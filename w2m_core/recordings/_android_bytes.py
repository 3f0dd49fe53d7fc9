"""The bytes of an Android sensor log: read into the reused scratch buffer, gunzipped when needed."""

from __future__ import annotations

import os
from pathlib import Path

from w2m_core.errors import RecordingError, RecordingNotFoundError
from w2m_core.recordings._android_scratch import _SCRATCH, _SCRATCH_MAX_BYTES
from w2m_core.recordings._file_io import _gunzip_if_needed, read_maybe_gzipped


def _read_file(path: Path) -> bytes | memoryview:
    """The content of a file, read into the scratch buffer when its size is known and moderate."""
    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        if not 0 < size < _SCRATCH_MAX_BYTES:
            return fh.read()
        view = memoryview(_SCRATCH.bytes_buffer(size + 1))[: size + 1]
        n = fh.readinto(view)
        if n <= size:
            return view[:n]
        return bytes(view) + fh.read()  # the file grew since fstat


def _load_bytes(path: Path) -> bytes | memoryview:
    """The (gunzipped) bytes of a log; a view of the scratch buffer where the file was read into it."""
    try:  # the common case first: a readable file (no separate existence checks)
        raw = _read_file(path)
    except OSError:
        if not path.exists():
            raise RecordingNotFoundError(f"{path}: no such Android sensor log; check the path") from None
        if path.is_dir():
            raise RecordingError(f"{path}: is a directory, expected an Android sensor log") from None
        return read_maybe_gzipped(path)
    return _gunzip_if_needed(path, raw)
