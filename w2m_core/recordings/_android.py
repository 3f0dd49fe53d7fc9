"""Android sensor logs (the Indoor Location Competition 2.0 layout), plain or gzipped.

The format (``docs/contracts.md``, "Android sensor log"): one line per sensor event,
``unix_ms<TAB>TYPE_...<TAB>values...``; header and trailer lines start with ``#`` and carry
``key:value`` pairs (``startTime``, ``Brand``, ``Model``, ``endTime`` ...). Values are Android
``SensorEvent.values``, usually followed by an accuracy field that this reader ignores:

========================================  ======================================================
type                                      values kept (units)
========================================  ======================================================
``TYPE_ACCELEROMETER``                    x, y, z (m/s^2, device frame, gravity included)
``TYPE_GYROSCOPE``                        x, y, z (rad/s)
``TYPE_MAGNETIC_FIELD``                   x, y, z (microtesla)
``TYPE_ROTATION_VECTOR``                  x, y, z (unit-quaternion vector part; w is recomputed)
``TYPE_*_UNCALIBRATED`` (the three above) x, y, z and the three bias estimates
``TYPE_WAYPOINT``                         x, y (metres, floor-map frame): ground truth, kept apart
========================================  ======================================================

Every other type (``TYPE_WIFI``, ``TYPE_BEACON``, ``TYPE_DIST1`` ...) is skipped and counted.

Two readers share this contract. The compiled one-pass scanner (``_android_scan.c``, built when the
package is installed with a C compiler at hand) reads a well-formed file: one pass over its bytes
finds the lines and fields, converts the numbers exactly (Clinger's fast path, otherwise ``strtod``:
correctly rounded, as Arrow's cast) and fills per-type tables; the arrays returned are read-only views
of those tables, without copies. It accepts only files that the vectorised reader reads without an
error, a backwards time or a repair, with the same bits in every array (checked by the tests on
generated, mutated and real logs), and declines every other file, which the vectorised reader then
reads: it names each error, or sorts.

The vectorised reader uses a fixed number of numpy and Arrow calls per file (not per line): one
numpy pass finds every tab and newline; the type fields of all data lines, as one zero-copy Arrow
binary array, are looked up in the known names at once (``pyarrow.compute.index_in``); per read type,
the byte spans of the timestamp and the values needed on every line are gathered as fixed-size
records into zero-copy Arrow string arrays (the type fields and separators between them are null
elements), and a single ``pyarrow.compute.cast`` converts them all to float64. The file-sized
working arrays are reused between calls (per thread). Only when a check fails is the offending line
located (by bisection for unparsable numbers). Without the compiled scanner it reads every file, about
three times slower.
"""

from __future__ import annotations

import gzip
import itertools
import math
import os
import threading
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, NoReturn, cast

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import RecordingError, RecordingNotFoundError
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints

try:  # the compiled scanner, built when the package is installed (a C compiler is needed)
    from w2m_core.recordings import _android_scan
except ImportError:  # pragma: no cover - without it the vectorised reader reads every file
    _android_scan = None  # type: ignore[assignment]

__all__ = [
    "AndroidLogReport",
    "ImuLog",
    "SensorSeries",
    "Waypoints",
    "read_android_log",
]

PathLike = str | os.PathLike[str]


# --------------------------------------------------------------------------------------------------
# the types read, and the types known to be skipped (so that counting them stays vectorised)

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


# --------------------------------------------------------------------------------------------------
# file access


def _gunzip_if_needed(path: Path, raw: bytes | memoryview) -> bytes | memoryview:
    if raw[:2] == b"\x1f\x8b":
        try:
            return gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise RecordingError(
                f"{path}: not a valid gzip file ({exc}); re-download or re-compress it"
            ) from exc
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


class _Scratch(threading.local):
    """Working memory of the reader, kept per thread between calls.

    Writing to freshly allocated memory costs a page fault per 4 KiB page, which for the few
    file-sized arrays of a read costs more than the work done in them; reusing them avoids that.
    Nothing returned by the reader points into this memory (the sensor arrays are copies).
    """

    def __init__(self) -> None:
        self.raw = bytearray()
        self.arrays: dict[str, NDArray[Any]] = {}

    def bytes_buffer(self, n: int) -> bytearray:
        """A buffer of at least ``n`` bytes."""
        if len(self.raw) < n:
            self.raw = bytearray(n + n // 8)
        return self.raw

    def array(self, key: str, n: int, dtype: type[Any]) -> NDArray[Any]:
        """A reused, uninitialised array of ``n`` elements (its first elements kept when it grows)."""
        a = self.arrays.get(key)
        if a is None or a.shape[0] < n or a.dtype != dtype:
            a = np.empty(max(n, 1024), dtype=dtype)
            if a.nbytes <= _SCRATCH_MAX_BYTES:
                self.arrays[key] = a
        return a[:n]


_SCRATCH = _Scratch()
_SCRATCH_MAX_BYTES = 16 << 20  # larger arrays are allocated afresh, not kept
_BLOCK = 1 << 20  # bytes scanned for separators at a time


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
    try:  # the common case first: a readable file (no separate existence checks)
        raw = _read_file(path)
    except OSError:
        if not path.exists():
            raise RecordingNotFoundError(f"{path}: no such Android sensor log; check the path") from None
        if path.is_dir():
            raise RecordingError(f"{path}: is a directory, expected an Android sensor log") from None
        return read_maybe_gzipped(path)
    return _gunzip_if_needed(path, raw)


# --------------------------------------------------------------------------------------------------
# vectorised scanning


@dataclass(frozen=True, slots=True)
class _Scan:
    """Byte positions of the lines and fields of a log.

    The separators are the tabs and newlines, and a virtual newline ending the file when its last
    byte is not one; field ``j`` is the text that ends at separator ``j`` (before a carriage return
    that ends a line).
    """

    buf: NDArray[np.uint8]
    fields: NDArray[np.int32] | NDArray[np.int64]  # field j spans bytes fields[2 j] to fields[2 j + 1]
    line_sep: NDArray[np.intp]  # (n_lines,) index of the separator (newline) ending each line
    line_start: NDArray[np.intp]  # (n_lines,) byte where each line starts
    line_end: NDArray[np.intp]  # (n_lines,) byte where each line's text ends (before any CR)


def _scan(data: bytes | memoryview) -> _Scan:
    buf = np.frombuffer(data, dtype=np.uint8)
    n = buf.size
    dtype = np.int64 if n >= 2**31 - 2 else np.int32
    cap = n // 8 + 64  # room for separators, grown when needed
    fields = _SCRATCH.array("fields", 2 * cap + 2, dtype)
    kinds = _SCRATCH.array("kinds", cap + 1, np.uint8)
    mask = _SCRATCH.array("mask", min(n, _BLOCK), np.bool_)
    newlines: list[tuple[NDArray[np.intp], NDArray[np.intp]]] = []  # (separator index, byte) per block
    fields[0] = 0
    k = 0  # separators found so far
    for a in range(0, n, _BLOCK):  # (one block unless the file is huge)
        block = buf[a : a + _BLOCK]
        is_sep = mask[: block.size]
        np.less_equal(block, _LF, out=is_sep)
        found = np.flatnonzero(is_sep)
        m = found.size
        if k + m > cap:
            cap = 2 * (k + m)
            fields = _grow(fields, "fields", 2 * cap + 2, 2 * k + 1)
            kinds = _grow(kinds, "kinds", cap + 1, k)
        np.add(found, a, out=fields[2 * k + 1 : 2 * (k + m) + 1 : 2], casting="unsafe")
        np.add(found, a + 1, out=fields[2 * k + 2 : 2 * (k + m) + 2 : 2], casting="unsafe")
        block_kinds = np.take(block, found, out=kinds[k : k + m])
        nl = np.flatnonzero(block_kinds == _LF)
        newlines.append((nl + k, found[nl] + a))
        k += m
    if n == 0 or buf[-1] != _LF:  # a virtual newline ends the last line
        fields[2 * k + 1] = n
        kinds[k] = _LF
        newlines.append((np.array([k]), np.array([n])))
        k += 1
    fields, kinds = fields[: 2 * k], kinds[:k]
    if k and kinds.min() < _TAB:  # other control bytes are part of fields: drop them
        keep = kinds >= _TAB
        seps = fields[1::2][keep]
        fields = np.empty(2 * seps.size, dtype=dtype)
        fields[0] = 0
        fields[1::2] = seps
        fields[2::2] = seps[:-1] + 1
        line_sep = np.flatnonzero(kinds[keep] == _LF)
        nl_pos = seps[line_sep].astype(np.intp)
    elif len(newlines) == 1:
        line_sep, nl_pos = newlines[0]
    else:
        line_sep = np.concatenate([sep for sep, _ in newlines])
        nl_pos = np.concatenate([pos for _, pos in newlines])
    line_start = np.empty_like(nl_pos)
    line_start[0] = 0
    np.add(nl_pos[:-1], 1, out=line_start[1:])
    line_end = nl_pos
    host = cast("bytes | bytearray", data.obj) if isinstance(data, memoryview) else data
    if host.find(b"\r", 0, n) >= 0:
        cr = (buf[nl_pos - 1] == _CR) & (nl_pos > line_start)  # (nl_pos - 1 >= 0 where it counts)
        fields[2 * line_sep[cr] + 1] -= 1
        line_end = nl_pos - cr
    return _Scan(buf, fields, line_sep, line_start, line_end)


def _grow(a: NDArray[Any], key: str, n: int, n_used: int) -> NDArray[Any]:
    """A scratch array of ``n`` elements that starts with the first ``n_used`` of ``a``."""
    new = _SCRATCH.array(key, n, a.dtype.type)
    if not np.may_share_memory(new, a):
        new[:n_used] = a[:n_used]
    return new


def _spans(
    data: pa.Buffer,
    offsets: NDArray[np.int32] | NDArray[np.int64],
    bitmap: NDArray[np.uint8],
    length: int,
    n_valid: int,
    kind: Literal["string", "binary"],
    offset: int = 0,
) -> pa.Array:
    """A zero-copy Arrow string or binary array over the bytes ``data``.

    Element ``i`` spans bytes ``offsets[offset + i]`` to ``offsets[offset + i + 1]``; it is valid where
    bit ``offset + i`` of ``bitmap`` is set (``n_valid`` elements), null elsewhere.
    """
    big = offsets.dtype == np.int64
    typ = (
        (pa.large_string() if big else pa.string())
        if kind == "string"
        else (pa.large_binary() if big else pa.binary())
    )
    return pa.Array.from_buffers(
        typ,
        length,
        [pa.py_buffer(bitmap), pa.py_buffer(offsets), data],
        null_count=length - n_valid,
        offset=offset,
    )


def _text(arr: pa.Array, index: int) -> str:
    """Element ``index`` of a string array, decoded leniently (for messages)."""
    raw = arr.view(pa.binary())[index].as_py()
    return bytes(raw or b"").decode("utf-8", errors="replace")


def _first_unparsable(arr: pa.Array) -> int:
    """Index of the first string that does not cast to float64 (bisection)."""
    lo, hi = 0, len(arr)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            pc.cast(arr.slice(0, mid), pa.float64())
            lo = mid
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            hi = mid
    return hi - 1


def _field_spans(
    fields: NDArray[np.int32] | NDArray[np.int64], first: NDArray[np.intp], n_fields: int
) -> NDArray[np.int32] | NDArray[np.int64]:
    """The byte spans of ``n_fields`` consecutive fields from each field in ``first``, flat.

    ``fields`` holds the first and one-past-the-last byte of every field of the file; the result is
    ``fields[2 j : 2 (j + n_fields)]`` for each ``j`` of ``first``, concatenated (one gather of
    fixed-size records, not one per number).
    """
    pair = 2 * fields.itemsize
    windows: NDArray[np.void] = np.ndarray(
        shape=(fields.shape[0] // 2 - n_fields + 1,),
        dtype=np.dtype((np.void, pair * n_fields)),
        buffer=fields,
        strides=(pair,),
    )
    out: NDArray[np.int32] | NDArray[np.int64] = windows[first].view(fields.dtype)
    return out


def _classify(data: pa.Buffer, type_span: NDArray[np.int32] | NDArray[np.int64]) -> NDArray[np.uint8]:
    """Type code of each data line: index into ``_NAMES``, or ``_UNKNOWN``.

    ``type_span`` holds, for each line, the first and one-past-the-last byte of its type field.
    """
    m = type_span.shape[0] // 2
    bitmap = np.full((2 * m + 6) // 8, 0x55, dtype=np.uint8)  # the names, not the gaps between them
    names = _spans(data, type_span, bitmap, 2 * m - 1, m, "binary")
    value_set = _NAME_SET if names.type == pa.binary() else _NAME_SET.cast(pa.large_binary())
    found = pc.index_in(names, value_set=value_set)
    o = found.offset
    code = np.frombuffer(found.buffers()[1], dtype=np.int32, count=o + 2 * m - 1)[o::2].astype(np.uint8)
    if found.null_count > m - 1:  # some names are unknown
        valid = np.unpackbits(np.frombuffer(found.buffers()[0], dtype=np.uint8), bitorder="little")
        code[valid[o : o + 2 * m - 1 : 2] == 0] = _UNKNOWN
    return code


def _unknown_names(
    buf: NDArray[np.uint8], t_start: NDArray[np.intp], t_end: NDArray[np.intp]
) -> dict[str, int]:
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


def _parse_header(
    buf: NDArray[np.uint8], spans: list[tuple[int, int]]
) -> tuple[dict[str, str], float | None, float | None, str | None]:
    """Header pairs, start and end time (s) and phone model from the ``#`` lines at byte ``spans``."""
    header: dict[str, str] = {}
    for a, b in spans[:_MAX_HEADER_LINES]:
        text = buf[a:b].tobytes().decode("utf-8", errors="replace")
        fields = [f.strip() for f in text[1:].split("\t")]
        if any(f.startswith("type:") for f in fields):  # a sensor description line
            continue
        for f in fields:
            key, sep, value = f.partition(":")
            if sep and key and key not in header:
                header[key] = value

    def time_s(key: str) -> float | None:
        try:
            v = float(header[key]) / 1000.0
        except (KeyError, ValueError):
            return None
        return v if np.isfinite(v) else None

    model = " ".join(header[k] for k in ("Brand", "Model") if header.get(k)) or None
    return header, time_s("startTime"), time_s("endTime"), model


# --------------------------------------------------------------------------------------------------
# the reader


def read_android_log(path: PathLike, *, on_backwards: Literal["error", "sort"] = "error") -> ImuLog:
    r"""Read an Android sensor log (``unix_ms<TAB>TYPE_...<TAB>values``), plain or gzipped.

    Parameters
    ----------
    path : the log; gzip is recognised by its magic bytes.
    on_backwards : what to do when a sensor's time goes backwards: ``"error"`` (default) raises a
        :class:`~w2m_core.errors.RecordingError` naming the line; ``"sort"`` sorts that sensor's
        events stably and counts the moved events in ``report.n_sorted_by_type``.

    Returns
    -------
    :class:`ImuLog`; every calibrated sensor is present (possibly with no events), the uncalibrated
    ones are ``None`` when absent, waypoints are kept apart.

    Raises
    ------
    RecordingNotFoundError
        The file does not exist.
    RecordingError
        Not gzip despite ``.gz``, a data line with no tab or fewer values than its type needs,
        non-numeric or non-finite values, time going backwards within a sensor, an empty file or one
        without accelerometer, gyroscope, magnetometer or rotation-vector rows. The message names the
        file and the line (1-based, header lines counted).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.txt"
    >>> _ = p.write_text(
    ...     "#\tstartTime:1000\n"
    ...     "1000\tTYPE_ACCELEROMETER\t0.1\t0.2\t9.8\t3\n"
    ...     "1005\tTYPE_WIFI\tssid\tbssid\t-60\t2412\t1000\n"
    ...     "1020\tTYPE_ACCELEROMETER\t0.0\t0.1\t9.7\t3\n"
    ...     "1030\tTYPE_WAYPOINT\t1.5\t2.5\n"
    ... )
    >>> log = read_android_log(p)
    >>> log.accelerometer.t_s.tolist(), log.accelerometer.values[:, 2].tolist()
    ([1.0, 1.02], [9.8, 9.7])
    >>> log.waypoints.xy_m.tolist(), dict(log.report.skipped_by_type), log.start_time_s
    ([[1.5, 2.5]], {'TYPE_WIFI': 1}, 1.0)
    """
    p = Path(path)
    data = _load_bytes(p)
    if not data or (len(data) < 65536 and not bytes(data).strip()):
        raise RecordingError(
            f"{p}: the file is empty; expected lines unix_ms<TAB>TYPE_...<TAB>values (an Android sensor log)"
        )
    log = _read_compiled(p, data) if _android_scan is not None else None
    return log if log is not None else _read_vectorised(p, data, on_backwards)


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
    rows_by_type = {_NAMES[k]: name_counts[k] for k in range(_N_READ) if name_counts[k]}
    if not any(name in _IMU_MAIN for name in rows_by_type):
        return None  # (the vectorised reader raises the error)
    skipped = {_NAMES[k]: name_counts[k] for k in range(_N_READ, len(_NAMES)) if name_counts[k]}
    buf = np.frombuffer(data, dtype=np.uint8)
    if unknown_spans:
        unknown = np.frombuffer(unknown_spans, dtype=np.int64).reshape(-1, 2).astype(np.intp)
        for name, c in _unknown_names(buf, unknown[:, 0], unknown[:, 1]).items():
            skipped[name] = skipped.get(name, 0) + c
    series: dict[str, SensorSeries] = {}
    for k, (t_bytes, v_bytes) in enumerate(tables):
        if name_counts[k]:  # (read-only arrays over the immutable bytes: no copies)
            t_s = np.frombuffer(t_bytes, dtype=np.float64)
            values = np.frombuffer(v_bytes, dtype=np.float64).reshape(name_counts[k], -1)
            series[_NAMES[k]] = SensorSeries._of_readonly(t_s, values)
    head = np.frombuffer(header_spans, dtype=np.int64).reshape(-1, 2)[:_MAX_HEADER_LINES]
    report = AndroidLogReport(
        path=p,
        n_lines=n_lines,
        rows_by_type=MappingProxyType(rows_by_type),
        skipped_by_type=MappingProxyType(skipped),
        n_sorted_by_type=MappingProxyType({}),
        n_header_lines=len(header_spans) // 16,
        n_blank_lines=n_blank,
    )
    return _assemble(series, report, buf, [(int(a), int(b)) for a, b in head.tolist()])


def _assemble(
    series: Mapping[str, SensorSeries],
    report: AndroidLogReport,
    buf: NDArray[np.uint8],
    header_spans: list[tuple[int, int]],
) -> ImuLog:
    """The :class:`ImuLog` of the series read (by type name), with the header of the ``#`` lines."""
    header, start_s, end_s, model = _parse_header(buf, header_spans)

    def main(name: str) -> SensorSeries:
        s = series.get(name)
        return s if s is not None else SensorSeries.empty(4 if name == "TYPE_ROTATION_VECTOR" else 3)

    wp = series.get("TYPE_WAYPOINT")
    return ImuLog(
        accelerometer=main("TYPE_ACCELEROMETER"),
        gyroscope=main("TYPE_GYROSCOPE"),
        magnetometer=main("TYPE_MAGNETIC_FIELD"),
        rotation_vector=main("TYPE_ROTATION_VECTOR"),
        waypoints=Waypoints(wp.t_s, wp.values)
        if wp is not None
        else Waypoints(np.zeros(0), np.zeros((0, 2))),
        report=report,
        accelerometer_uncalibrated=series.get("TYPE_ACCELEROMETER_UNCALIBRATED"),
        gyroscope_uncalibrated=series.get("TYPE_GYROSCOPE_UNCALIBRATED"),
        magnetometer_uncalibrated=series.get("TYPE_MAGNETIC_FIELD_UNCALIBRATED"),
        start_time_s=start_s,
        end_time_s=end_s,
        phone_model=model,
        header=MappingProxyType(header),
    )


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
    skipped = {_NAMES[k]: int(counts[k]) for k in range(_N_READ, len(_NAMES)) if counts[k]}
    if counts[_UNKNOWN]:
        unknown = type_span.reshape(-1, 2)[code == _UNKNOWN]
        for name, c in _unknown_names(buf, unknown[:, 0], unknown[:, 1]).items():
            skipped[name] = skipped.get(name, 0) + c
    rows_by_type = {_NAMES[k]: int(counts[k]) for k in range(_N_READ) if counts[k]}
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
    report = AndroidLogReport(
        path=p,
        n_lines=n_lines,
        rows_by_type=MappingProxyType(rows_by_type),
        skipped_by_type=MappingProxyType(skipped),
        n_sorted_by_type=MappingProxyType(sorted_counts),
        n_header_lines=int(header_lines.size),
        n_blank_lines=int(np.count_nonzero(blank)),
    )
    spans = list(zip(scan.line_start[head].tolist(), scan.line_end[head].tolist(), strict=True))
    return _assemble(read, report, buf, spans)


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
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            bad = _first_unparsable(span)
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


ANDROID_SUFFIXES = (".txt", ".txt.gz", ".log", ".log.gz")


def is_android_log_path(path: str | os.PathLike[str]) -> bool:
    """Whether a file name looks like an Android sensor log (``.txt``/``.log``, plain or gzipped)."""
    name = os.fspath(path).lower()
    return name.endswith(ANDROID_SUFFIXES)
