"""Error location of the vectorised Android-log reader: the line and field that broke a check.

Called only once a vectorised check has failed (a cast, a finiteness test, a time order), so that
the common path pays nothing for locating errors; each raises a
:class:`~w2m_core.errors.RecordingError` naming the file, the line (1-based, header lines counted),
the type and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal, NoReturn

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import RecordingError
from w2m_core.recordings._android_names import _NAMES
from w2m_core.recordings._columns import _first_unparsable

_CAST_ERRORS = (pa.ArrowInvalid, pa.ArrowNotImplementedError)


def _text(arr: pa.Array, index: int) -> str:
    """Element ``index`` of a string array, decoded leniently (for messages)."""
    raw = arr.view(pa.binary())[index].as_py()
    return bytes(raw or b"").decode("utf-8", errors="replace")


def _check_backwards(
    path: Path,
    data_lines: NDArray[np.intp],
    group: list[tuple[int, NDArray[np.intp]]],
    back: NDArray[np.bool_],
    t_ms: NDArray[np.float64],
    on_backwards: Literal["error", "sort"],
) -> None:
    """Raise a RecordingError for the first time going backwards, unless ``on_backwards="sort"``."""
    if on_backwards == "sort":
        return
    j = int(np.argmax(back)) + 1
    row = 0
    for k, sel in group:
        if j < row + sel.size:
            raise RecordingError(
                f"{path} line {int(data_lines[sel[j - row]]) + 1}: {_NAMES[k]} time goes backwards "
                f"({t_ms[j]:.0f} ms after {t_ms[j - 1]:.0f} ms); sort the file or read it with "
                "on_backwards='sort'"
            )
        row += sel.size


def _field_name(element: int, n_values: int) -> str:
    """The field of element ``element`` (of ``2 (n_values + 2)`` per line) of a numeric span array."""
    col = element % (2 * (n_values + 2))
    return "unix_ms" if col == 0 else f"value {(col - 2) // 2}"


def _raise_unparsable(
    path: Path,
    data_lines: NDArray[np.intp],
    spans: list[pa.Array],
    blocks: list[tuple[int, NDArray[np.intp], int]],
) -> NoReturn:
    """Raise a RecordingError for the field, first in the file, that is not a number."""
    first: tuple[int, pa.Array, int, NDArray[np.intp], int, int] | None = None
    for span, (k, sel, n_values) in zip(spans, blocks, strict=True):
        try:
            pc.cast(span, pa.float64())
        except _CAST_ERRORS:
            bad = _first_unparsable(span, _CAST_ERRORS)
            off_type = np.int32 if span.type == pa.string() else np.int64
            start = int(np.frombuffer(span.buffers()[1], dtype=off_type)[span.offset + bad])
            if first is None or start < first[0]:
                first = (start, span, k, sel, n_values, bad)
    if first is None:  # pragma: no cover - the cast of all failed, so one of them fails
        raise RecordingError(f"{path}: a value is not a number")
    _, span, k, sel, n_values, bad = first
    line = int(data_lines[sel[bad // (2 * (n_values + 2))]]) + 1
    raise RecordingError(
        f"{path} line {line}: {_NAMES[k]} {_field_name(bad, n_values)} {_text(span, bad)!r} is not a "
        "number; fix or drop the line"
    )


def _raise_nonfinite(
    path: Path,
    data_lines: NDArray[np.intp],
    spans: list[pa.Array],
    blocks: list[tuple[int, NDArray[np.intp], int]],
    numbers: NDArray[np.float64],
) -> None:
    """Raise a RecordingError for the first non-finite number, in block order (if there is one)."""
    pos = 0
    for span, (k, sel, n_values) in zip(spans, blocks, strict=True):
        width = 2 * (n_values + 2)
        block = numbers[pos : pos + width * sel.size].reshape(sel.size, width)
        pos += width * sel.size
        finite = np.isfinite(np.c_[block[:, :1], block[:, 4::2]])
        if not finite.all():
            row, col = divmod(int(np.argmax(~finite)), n_values + 1)
            bad = row * width + (2 * col + 2 if col else 0)
            raise RecordingError(
                f"{path} line {int(data_lines[sel[row]]) + 1}: {_NAMES[k]} {_field_name(bad, n_values)} "
                f"{_text(span, bad)!r} is not a finite number; fix or drop the line"
            )
