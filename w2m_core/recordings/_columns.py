"""Columns of recording tables as float64 numbers, and the check that a column is named once.

Shared by the walk-file, IMU-table and Android-log readers; a value that is not a number is located
by bisection (:func:`_first_unparsable`) only once a cast of the whole column has failed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import RecordingError


def _first_unparsable(arr: pa.Array, errors: tuple[type[Exception], ...] = (pa.ArrowInvalid,)) -> int:
    """Index of the first string that does not cast to float64 (bisection, O(n log n)).

    ``errors`` are the exceptions of a failed cast.
    """
    lo, hi = 0, len(arr)  # arr[:lo] casts, arr[:hi] does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            pc.cast(arr.slice(0, mid), pa.float64())
            lo = mid
        except errors:
            hi = mid
    return hi - 1


def _time_steps(
    path: Path, t: NDArray[np.float64], where: Callable[[int], str], decimals: int, advice: str
) -> NDArray[np.float64]:
    """(n - 1,) the steps of the times ``t`` (n,), seconds; raises where time goes backwards.

    The message shows the two times with ``decimals`` decimals and ends with ``advice``.
    """
    dt = np.diff(t)
    back = dt < 0
    if back.any():
        k = int(np.argmax(back)) + 1
        raise RecordingError(
            f"{path}{where(k)}: t_s goes backwards ({t[k]:.{decimals}f} after {t[k - 1]:.{decimals}f}); {advice}"
        )
    return dt


def _check_named_once(path: Path, names: Sequence[str], columns: Sequence[str], where: str) -> None:
    """Raise a RecordingError naming the ``columns`` that appear more than once in ``names``."""
    doubled = [c for c in columns if names.count(c) > 1]
    if doubled:
        raise RecordingError(f"{path}{where}: column(s) {', '.join(doubled)} appear more than once; keep one")


def _column_to_float(
    path: Path, column: pa.ChunkedArray, name: str, where: Callable[[int], str]
) -> NDArray[np.float64]:
    """Column ``name`` as (n,) float64: numbers, strings holding numbers, or timestamps (``t_s``, seconds).

    ``where(row)`` names a 0-based data row in messages (`` line 12``, `` row 3``).
    """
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
