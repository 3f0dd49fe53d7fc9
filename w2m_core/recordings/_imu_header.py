"""The ``# key: value`` comments of an IMU table (Parquet: its schema metadata), read and written.

The reserved keys (``start_time_s``, ``end_time_s``, ``phone_model``) fill the ``ImuLog`` fields of
those names; the other pairs are ``ImuLog.header``, first occurrence kept.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from w2m_core.errors import RecordingError
from w2m_core.recordings._imu_schema import _KEY, RESERVED_HEADER_KEYS
from w2m_core.types import ImuLog


def _comment_pair(text: str) -> tuple[str, str] | None:
    """``(key, value)`` of a ``# key: value`` comment line, or None for a free-form comment."""
    key, sep, value = text.lstrip("#").strip().partition(":")
    key = key.strip()
    if not sep or not _KEY.fullmatch(key):
        return None
    return key, value.strip()


def _header_fields(
    path: Path, pairs: list[tuple[str, str, str]]
) -> tuple[dict[str, str], float | None, float | None, str | None]:
    """Split ``(key, value, where)`` pairs into the header mapping and the reserved fields."""
    header: dict[str, str] = {}
    reserved: dict[str, tuple[str, str]] = {}
    for key, value, where in pairs:
        if key in RESERVED_HEADER_KEYS:
            reserved.setdefault(key, (value, where))
        else:
            header.setdefault(key, value)

    def time_s(key: str) -> float | None:
        if key not in reserved:
            return None
        value, where = reserved[key]
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if not np.isfinite(v):
            raise RecordingError(
                f"{path}{where}: {key} is {value!r}; expected Unix seconds, or drop the line"
            )
        return v

    model = reserved["phone_model"][0] if "phone_model" in reserved else None
    return header, time_s("start_time_s"), time_s("end_time_s"), model or None


def _header_pairs(log: ImuLog) -> list[tuple[str, str]]:
    """The ``(key, value)`` pairs a writer stores for a log: reserved fields first, then its header."""
    pairs: list[tuple[str, str]] = []
    if log.phone_model:
        pairs.append(("phone_model", " ".join(log.phone_model.split())))
    for key, v in (("start_time_s", log.start_time_s), ("end_time_s", log.end_time_s)):
        if v is not None:
            pairs.append((key, repr(float(v))))
    for key, value in log.header.items():
        if _KEY.fullmatch(key) and key not in RESERVED_HEADER_KEYS:
            pairs.append((key, " ".join(str(value).split())))
    return pairs
