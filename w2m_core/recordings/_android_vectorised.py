"""The vectorised Android-log reader: a fixed number of numpy and Arrow calls per file, not per line.

One numpy pass finds every tab and newline (:mod:`._android_fields`); the type fields of all data
lines, as one zero-copy Arrow binary array, are looked up in the known names at once
(``pyarrow.compute.index_in``); per read type, the byte spans of the timestamp and the values needed
on every line are gathered as fixed-size records into zero-copy Arrow string arrays (the type fields
and separators between them are null elements), and a single ``pyarrow.compute.cast`` converts them
all to float64. The file-sized working arrays are reused between calls (per thread). Only when a
check fails is the offending line located (:mod:`._android_errors`, by bisection for unparsable
numbers). It reads every file: the ones the compiled scanner declines, and all of them where the
scanner is not built.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Literal

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import RecordingError
from w2m_core.recordings._android_arrow import _classify, _field_spans, _spans
from w2m_core.recordings._android_errors import _check_backwards, _raise_nonfinite, _raise_unparsable
from w2m_core.recordings._android_fields import _scan
from w2m_core.recordings._android_header import _assemble, _report
from w2m_core.recordings._android_names import (
    _GROUPS,
    _HASH,
    _IMU_MAIN,
    _MAX_HEADER_LINES,
    _N_READ,
    _N_TABS_NEEDED,
    _N_VALUES,
    _NAMES,
    _ROW_BITMAPS,
    _UNKNOWN,
    _add_unknown_names,
    _counts_by_name,
)
from w2m_core.types import ImuLog, SensorSeries


def _read_vectorised(p: Path, data: bytes | memoryview, on_backwards: Literal["error", "sort"]) -> ImuLog:
    """The log read by the vectorised numpy and Arrow scan (every file, every error)."""
    scan = _scan(data)
    buf, line_sep = scan.buf, scan.line_sep
    n_lines = int(line_sep.shape[0])
    blank = scan.line_end <= scan.line_start
    is_header = buf[scan.line_start] == _HASH  # (a blank line starts with its CR or LF)
    data_lines = np.flatnonzero(~(blank | is_header))
    first_tab = np.empty_like(line_sep)  # index of the separator ending each line's first field
    first_tab[0] = 0
    np.add(line_sep[:-1], 1, out=first_tab[1:])
    first_tab = first_tab[data_lines]
    n_tabs = line_sep[data_lines] - first_tab
    if data_lines.size and n_tabs.min() == 0:
        k = int(data_lines[np.argmax(n_tabs == 0)])
        text = buf[scan.line_start[k] : scan.line_end[k]].tobytes()[:40]
        raise RecordingError(
            f"{p} line {k + 1}: {text.decode('utf-8', errors='replace')!r} has no tab; every data line is "
            "unix_ms<TAB>TYPE_...<TAB>values (is the line truncated?)"
        )

    fields = scan.fields
    data_buf = pa.py_buffer(buf)

    code = np.zeros(0, dtype=np.uint8)
    if data_lines.size:
        type_span = _field_spans(fields, first_tab + 1, 1)
        code = _classify(data_buf, type_span)
    counts = np.bincount(code, minlength=256)
    skipped = _counts_by_name(counts, _N_READ, len(_NAMES))
    if counts[_UNKNOWN]:
        _add_unknown_names(skipped, buf, type_span.reshape(-1, 2)[code == _UNKNOWN])
    rows_by_type = _counts_by_name(counts, 0, _N_READ)
    short = n_tabs <= _N_TABS_NEEDED.take(code)
    if short.any():  # the first short line of the first type (in the order of _READ) that has one
        j = int(np.flatnonzero(short & (code == code[short].min()))[0])
        raise RecordingError(
            f"{p} line {int(data_lines[j]) + 1}: {_NAMES[code[j]]} has {int(n_tabs[j]) - 1} value(s), it "
            f"needs at least {_N_VALUES[code[j]]}; the line is truncated, drop or repair it"
        )
    if not any(name in _IMU_MAIN for name in rows_by_type):
        raise RecordingError(
            f"{p}: no accelerometer, gyroscope, magnetometer or rotation-vector rows in {n_lines} line(s); "
            "is it an Android sensor log (unix_ms<TAB>TYPE_...<TAB>values)?"
        )

    # the data lines sorted by type code: each read type is a run, in the order of _READ
    order = np.argsort(code, kind="stable")
    run_start = [0, *itertools.accumulate(counts[:_N_READ].tolist())]  # code k: rows run_start[k:k + 2]

    # Per read type, one zero-copy string array: per line the fields from the timestamp to the last
    # value needed, with the type field and the separators null (see _ROW_BITMAPS); a null pad
    # follows each, so that every line takes `width` numbers. One cast converts them all.
    chunks: list[pa.Array] = []
    pad = pa.nulls(1, pa.string() if fields.dtype == np.int32 else pa.large_string())
    blocks: list[tuple[int, NDArray[np.intp], int]] = []  # (type code, rows of data_lines, values per line)
    for k0, k1, n_values in _GROUPS:
        sel = order[run_start[k0] : run_start[k1]]
        if sel.size == 0:
            continue
        width = 2 * (n_values + 2)
        offsets = _field_spans(fields, first_tab[sel], n_values + 2)
        pattern = _ROW_BITMAPS[n_values]
        bitmap = np.tile(pattern, -(-sel.size * width // (8 * pattern.size)))
        row = 0
        for k in range(k0, k1):
            n_rows = int(counts[k])
            if n_rows:
                span = _spans(
                    data_buf,
                    offsets,
                    bitmap,
                    width * n_rows - 1,
                    (n_values + 1) * n_rows,
                    "string",
                    width * row,
                )
                chunks += [span, pad]
                blocks.append((k, sel[row : row + n_rows], n_values))
                row += n_rows
    try:
        parsed = pc.cast(pa.chunked_array(chunks), pa.float64())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        _raise_unparsable(p, data_lines, chunks[::2], blocks)
    out = parsed.chunk(0) if parsed.num_chunks == 1 else parsed.combine_chunks()
    numbers = np.frombuffer(out.buffers()[1], dtype=np.float64, count=out.offset + len(out))[out.offset :]
    if not np.isfinite(numbers).all():  # (null elements are zeros, or garbage that this check skips)
        _raise_nonfinite(p, data_lines, chunks[::2], blocks, numbers)

    series: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    sorted_counts: dict[str, int] = {}
    pos = 0
    for k0, k1, n_values in _GROUPS:
        width = 2 * (n_values + 2)
        group = [(k, sel) for k, sel, _ in blocks if k0 <= k < k1]
        n_rows = sum(sel.size for _, sel in group)
        if not n_rows:
            continue
        rows = numbers[pos : pos + width * n_rows].reshape(n_rows, width)
        pos += width * n_rows
        t_ms, t_s = rows[:, 0], rows[:, 0] / 1000.0
        back = np.diff(t_s) < 0
        row = 0
        for _, sel in group:
            row += sel.size
            if row < n_rows:
                back[row - 1] = False  # (the next type starts there)
        if back.any():
            _check_backwards(p, data_lines, group, back, t_ms, on_backwards)
        row = 0
        for k, sel in group:
            name, t_k, v_k = _NAMES[k], t_s[row : row + sel.size], rows[row : row + sel.size, 4::2]
            back_k = back[row : row + sel.size - 1]
            row += sel.size
            if back_k.any():  # (with on_backwards="sort")
                order_t = np.argsort(t_k, kind="stable")
                sorted_counts[name] = int(np.count_nonzero(order_t != np.arange(order_t.size)))
                t_k, v_k = t_k[order_t], v_k[order_t]
            series[name] = (t_k, v_k)

    read = {
        name: SensorSeries._of_checked(  # finite, sorted, shapes (n,) and (n, k)
            t_s, _rotation_vector_to_quaternion(v) if name == "TYPE_ROTATION_VECTOR" else v
        )
        for name, (t_s, v) in series.items()
    }
    header_lines = np.flatnonzero(is_header)
    head = header_lines[:_MAX_HEADER_LINES]
    report = _report(
        p, n_lines, rows_by_type, skipped, sorted_counts, int(header_lines.size), int(np.count_nonzero(blank))
    )
    spans = list(zip(scan.line_start[head].tolist(), scan.line_end[head].tolist(), strict=True))
    return _assemble(read, report, buf, spans)


def _rotation_vector_to_quaternion(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 3) Android rotation-vector values to (n, 4) unit quaternions ``(x, y, z, w)``.

    ``w = sqrt(max(1 - |xyz|^2, 0))``, then ``q / |q|`` (``q`` itself where ``|q| = 0``); the sums
    run left to right.
    """
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    with np.errstate(over="ignore", invalid="ignore"):  # absurd values: validation flags them
        xyz2 = x * x + y * y + z * z
        w = np.sqrt(np.maximum(1.0 - xyz2, 0.0))
        norm = np.sqrt(xyz2 + w * w)
        norm[~(norm > 0)] = 1.0
        q = np.empty((v.shape[0], 4))
        np.divide(v[:, :3], norm[:, None], out=q[:, :3])
        np.divide(w, norm, out=q[:, 3])
    return q
