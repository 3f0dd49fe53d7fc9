"""Helpers of the recordings tests: files written from text, errors checked to name the file."""

from __future__ import annotations

import gzip
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from w2m_core.errors import RecordingError


def write_recording(tmp_path: Path, text: str | bytes, name: str) -> Path:
    """Write ``text`` (UTF-8) to ``tmp_path / name``, gzipped when the name ends in ``.gz``."""
    p = tmp_path / name
    data = text.encode() if isinstance(text, str) else text
    p.write_bytes(gzip.compress(data) if name.endswith(".gz") else data)
    return p


def recording_error(read: Callable[[Path], Any], path: Path, where: str | None = None) -> str:
    """The message of the RecordingError that ``read(path)`` raises; it names the file (and ``where``)."""
    with pytest.raises(RecordingError) as info:
        read(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    if where is not None:
        assert f"{where}:" in msg, msg
    return msg
