"""The bridge to the compiled one-pass scanner of Android sensor logs (``_android_scan.c``).

The scanner is built when the package is installed with a C compiler at hand. It reads a
well-formed file: one pass over its bytes finds the lines and fields, converts the numbers exactly
(Clinger's fast path, otherwise ``strtod``: correctly rounded, as Arrow's cast) and fills per-type
tables; the arrays returned are read-only views of those tables, without copies. It accepts only
files that the vectorised reader reads without an error, a backwards time or a repair, with the same
bits in every array (checked by the tests on generated, mutated and real logs), and declines every
other file, which the vectorised reader then reads: it names each error, or sorts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from w2m_core.recordings._android_header import _assemble, _report
from w2m_core.recordings._android_names import (
    _IMU_MAIN,
    _MAX_HEADER_LINES,
    _N_READ,
    _N_VALUES,
    _NAME_BYTES,
    _NAMES,
    _QUATERNION_CODE,
    _add_unknown_names,
    _counts_by_name,
)
from w2m_core.types import ImuLog, SensorSeries

__all__ = ["_android_scan", "_read_compiled"]

try:  # the compiled scanner, built when the package is installed (a C compiler is needed)
    from w2m_core.recordings import _android_scan
except ImportError:  # pragma: no cover - without it the vectorised reader reads every file
    _android_scan = None  # type: ignore[assignment]


def _read_compiled(p: Path, data: bytes | memoryview) -> ImuLog | None:
    """The log read by the compiled one-pass scanner, or ``None`` where it declines the file.

    The scanner (``_android_scan.c``) accepts only files that :func:`_read_vectorised` reads without
    error, time going backwards or anything to repair, and returns the same numbers (correctly
    rounded conversions in both); anything else is left to :func:`_read_vectorised`, which names the
    error or sorts.
    """
    assert _android_scan is not None
    found = _android_scan.scan(data, _NAME_BYTES, _N_VALUES, _QUATERNION_CODE)
    if found is None:
        return None
    n_lines, n_blank, header_spans, name_counts, unknown_spans, tables = found
    rows_by_type = _counts_by_name(name_counts, 0, _N_READ)
    if not any(name in _IMU_MAIN for name in rows_by_type):
        return None  # (the vectorised reader raises the error)
    skipped = _counts_by_name(name_counts, _N_READ, len(_NAMES))
    buf = np.frombuffer(data, dtype=np.uint8)
    if unknown_spans:
        unknown = np.frombuffer(unknown_spans, dtype=np.int64).reshape(-1, 2).astype(np.intp)
        _add_unknown_names(skipped, buf, unknown)
    series: dict[str, SensorSeries] = {}
    for k, (t_bytes, v_bytes) in enumerate(tables):
        if name_counts[k]:  # (read-only arrays over the immutable bytes: no copies)
            t_s = np.frombuffer(t_bytes, dtype=np.float64)
            values = np.frombuffer(v_bytes, dtype=np.float64).reshape(name_counts[k], -1)
            series[_NAMES[k]] = SensorSeries._of_readonly(t_s, values)
    head = np.frombuffer(header_spans, dtype=np.int64).reshape(-1, 2)[:_MAX_HEADER_LINES]
    report = _report(p, n_lines, rows_by_type, skipped, {}, len(header_spans) // 16, n_blank)
    return _assemble(series, report, buf, [(int(a), int(b)) for a, b in head.tolist()])
