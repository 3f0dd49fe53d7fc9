"""The sensor types of an Android sensor log: which are read, their values, their codes and counts.

A type's *code* is its index in :data:`_NAMES`: first the types read (in the order of :data:`_READ`),
then the types known to be skipped (so that counting them stays vectorised); names not in
:data:`_NAMES` have the code :data:`_UNKNOWN` and are counted by name.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

# name -> (attribute, number of values needed)
_READ: dict[str, tuple[str, int]] = {
    "TYPE_ACCELEROMETER": ("accelerometer", 3),
    "TYPE_GYROSCOPE": ("gyroscope", 3),
    "TYPE_MAGNETIC_FIELD": ("magnetometer", 3),
    "TYPE_ROTATION_VECTOR": ("rotation_vector", 3),
    "TYPE_ACCELEROMETER_UNCALIBRATED": ("accelerometer_uncalibrated", 6),
    "TYPE_GYROSCOPE_UNCALIBRATED": ("gyroscope_uncalibrated", 6),
    "TYPE_MAGNETIC_FIELD_UNCALIBRATED": ("magnetometer_uncalibrated", 6),
    "TYPE_WAYPOINT": ("waypoints", 2),
}
_IMU_MAIN = ("TYPE_ACCELEROMETER", "TYPE_GYROSCOPE", "TYPE_MAGNETIC_FIELD", "TYPE_ROTATION_VECTOR")
_SKIPPED_KNOWN = (
    "TYPE_WIFI",
    "TYPE_BEACON",
    "TYPE_BLUE",
    "TYPE_BLU4",
    "TYPE_DIST1",
    "TYPE_DIST2",
    "TYPE_SENSOR_MAGNETIC_FIELD_ACCURACY_CHANGED",
    "TYPE_GAME_ROTATION_VECTOR",
    "TYPE_LINEAR_ACCELERATION",
    "TYPE_GRAVITY",
    "TYPE_PRESSURE",
    "TYPE_STEP_DETECTOR",
    "TYPE_STEP_COUNTER",
    "TYPE_LIGHT",
)
_NAMES: tuple[str, ...] = (*_READ, *_SKIPPED_KNOWN)
_N_READ = len(_READ)
_NAME_BYTES = tuple(name.encode() for name in _NAMES)
_NAME_SET = pa.array(_NAME_BYTES, type=pa.binary())
_N_VALUES = tuple(n for _, n in _READ.values())
_QUATERNION_CODE = _NAMES.index("TYPE_ROTATION_VECTOR")  # converted to quaternions when read


def _runs_of_equal_value_counts() -> tuple[tuple[int, int, int], ...]:
    """Runs of consecutive read types with the same number of values: (first code, end code, n)."""
    runs: list[tuple[int, int, int]] = []
    for n_values, codes in itertools.groupby(range(_N_READ), key=lambda k: _N_VALUES[k]):
        first, *rest = codes
        runs.append((first, (rest[-1] if rest else first) + 1, n_values))
    return tuple(runs)


_GROUPS = _runs_of_equal_value_counts()  # the types of a run are parsed together


def _row_bitmap(n_values: int) -> NDArray[np.uint8]:
    """One period of the validity bitmap of the numeric spans of lines with ``n_values`` values.

    A line gives ``2 (n_values + 2)`` elements: timestamp, tab, type, tab, value 1, tab, ... value n,
    and the gap to the next line; the timestamp and the values are valid.
    """
    width = 2 * (n_values + 2)
    row = np.zeros(width, dtype=bool)
    row[0] = True
    row[4 : 2 * n_values + 3 : 2] = True
    return np.packbits(np.tile(row, 8 // math.gcd(width, 8)), bitorder="little")


_ROW_BITMAPS = {n: _row_bitmap(n) for n in sorted(set(_N_VALUES))}
_UNKNOWN = 255  # the type code of names not in _NAMES
_N_TABS_NEEDED = np.zeros(256, dtype=np.intp)  # per type code, the tabs a line needs minus one
_N_TABS_NEEDED[:_N_READ] = _N_VALUES
_MAX_TYPE_LEN = 64
_MAX_HEADER_LINES = 10_000

_TAB, _LF, _CR, _HASH = 9, 10, 13, ord("#")


def _counts_by_name(counts: Sequence[int] | NDArray[np.intp], first: int, end: int) -> dict[str, int]:
    """Per type name, the nonzero ``counts`` (indexed by type code) of the codes ``first`` to ``end - 1``."""
    return {_NAMES[k]: int(counts[k]) for k in range(first, end) if counts[k]}


def _add_unknown_names(skipped: dict[str, int], buf: NDArray[np.uint8], spans: NDArray[np.intp]) -> None:
    """Count in ``skipped`` the unknown type names whose bytes in ``buf`` span ``spans`` (m, 2)."""
    for name, c in _unknown_names(buf, spans[:, 0], spans[:, 1]).items():
        skipped[name] = skipped.get(name, 0) + c


def _unknown_names(
    buf: NDArray[np.uint8], t_start: NDArray[np.intp], t_end: NDArray[np.intp]
) -> dict[str, int]:
    """Per name, the lines whose type field spans bytes ``t_start`` to ``t_end`` (its first 64 bytes)."""
    length = np.minimum(t_end - t_start, _MAX_TYPE_LEN)
    cols = np.arange(_MAX_TYPE_LEN)
    idx = np.minimum(t_start[:, None] + cols, buf.size - 1)
    tok = np.where(cols < length[:, None], buf[idx], 0).astype(np.uint8)
    names, counts = np.unique(tok.view(f"S{_MAX_TYPE_LEN}").ravel(), return_counts=True)
    out: dict[str, int] = {}
    for name, count in zip(names.tolist(), counts.tolist(), strict=True):
        key = name.decode("utf-8", errors="replace") or "<empty>"
        out[key] = out.get(key, 0) + int(count)
    return out
