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

Parsing is vectorised: the whole file is scanned once with numpy for tabs and newlines, each line is
classified by comparing its type field byte-wise with the known names, and the numeric fields of all
kept lines are gathered into one Arrow string array and converted to float64 in a single C call.
Only when a check fails is the offending line located (by bisection for unparsable numbers).
"""

from __future__ import annotations

import gzip
import os
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Literal, NoReturn

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError, RecordingError, RecordingNotFoundError
from w2m_core.types import readonly_array

__all__ = [
    "AndroidLogReport",
    "ImuLog",
    "SensorSeries",
    "Waypoints",
    "read_android_log",
]

PathLike = str | os.PathLike[str]


@dataclass(frozen=True, slots=True, eq=False)
class SensorSeries:
    """The events of one sensor.

    Attributes
    ----------
    t_s : (n,) float64, seconds, Unix time (``unix_ms / 1000``), non-decreasing.
    values : (n, k) float64, the sensor's values in its units (see the module docstring).
    """

    t_s: NDArray[np.float64]
    values: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=np.float64)
        v = np.asarray(self.values, dtype=np.float64)
        if t.ndim != 1 or v.ndim != 2 or v.shape[0] != t.shape[0]:
            raise InvalidInputError(f"t_s {t.shape} and values {v.shape} must have shapes (n,) and (n, k)")
        if t.shape[0] > 1 and np.any(np.diff(t) < 0):
            raise InvalidInputError("sensor t_s goes backwards; sort the events first")
        object.__setattr__(self, "t_s", readonly_array(t))
        object.__setattr__(self, "values", readonly_array(v))

    @property
    def n_samples(self) -> int:
        """Number of events."""
        return int(self.t_s.shape[0])

    @property
    def rate_hz(self) -> float:
        """Median event rate in Hz (0.0 with fewer than two distinct times)."""
        dt = np.diff(self.t_s)
        dt = dt[dt > 0]
        return float(1.0 / np.median(dt)) if dt.size else 0.0

    @classmethod
    def empty(cls, n_values: int) -> SensorSeries:
        """A series without events, ``values`` of shape ``(0, n_values)``."""
        return cls(np.zeros(0), np.zeros((0, n_values)))


@dataclass(frozen=True, slots=True, eq=False)
class Waypoints:
    """Ground-truth positions labelled by the surveyor (never an odometry input).

    Attributes
    ----------
    t_s : (n,) float64, seconds, Unix time.
    xy_m : (n, 2) float64, metres, floor-map frame.
    """

    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=np.float64)
        xy = np.asarray(self.xy_m, dtype=np.float64).reshape(-1, 2)
        if t.shape != (xy.shape[0],):
            raise InvalidInputError(f"t_s {t.shape} and xy_m {xy.shape} must have shapes (n,) and (n, 2)")
        object.__setattr__(self, "t_s", readonly_array(t))
        object.__setattr__(self, "xy_m", readonly_array(xy))

    @property
    def n_points(self) -> int:
        """Number of waypoints."""
        return int(self.t_s.shape[0])


@dataclass(frozen=True, slots=True)
class AndroidLogReport:
    """What :func:`read_android_log` found in a file.

    Attributes
    ----------
    path : the file read.
    n_lines : lines in the file (header, blank and data lines).
    rows_by_type : data rows kept, per ``TYPE_...`` name.
    skipped_by_type : data rows skipped because their type is not read (``TYPE_WIFI`` ...).
    n_sorted_by_type : per kept type, events that came earlier than the one before them and were
        moved by the stable sort (only with ``on_backwards="sort"``; otherwise such a file is an error).
    n_header_lines : lines starting with ``#``.
    n_blank_lines : empty lines (ignored).
    """

    path: Path
    n_lines: int
    rows_by_type: Mapping[str, int]
    skipped_by_type: Mapping[str, int]
    n_sorted_by_type: Mapping[str, int]
    n_header_lines: int
    n_blank_lines: int

    @property
    def n_skipped(self) -> int:
        """All skipped data rows."""
        return int(sum(self.skipped_by_type.values()))


@dataclass(frozen=True, slots=True, eq=False)
class ImuLog:
    """The inertial part of an Android sensor log, with its ground truth kept apart.

    Attributes
    ----------
    accelerometer : ``TYPE_ACCELEROMETER``, values (n, 3) m/s^2, device frame, gravity included.
    gyroscope : ``TYPE_GYROSCOPE``, values (n, 3) rad/s, device frame.
    magnetometer : ``TYPE_MAGNETIC_FIELD``, values (n, 3) microtesla, device frame.
    rotation_vector : ``TYPE_ROTATION_VECTOR`` as unit quaternions, values (n, 4) ``(x, y, z, w)``,
        rotating device-frame vectors into the Android world frame (x east, y north, z up).
    accelerometer_uncalibrated, gyroscope_uncalibrated, magnetometer_uncalibrated : the
        ``*_UNCALIBRATED`` variants, values (n, 6): raw x, y, z then the bias estimates; ``None``
        when the file has none.
    waypoints : ``TYPE_WAYPOINT`` ground truth (possibly empty).
    start_time_s, end_time_s : header ``startTime`` / ``endTime`` in Unix seconds, when present.
    phone_model : header ``Brand`` and ``Model`` joined by a space, when present.
    header : every ``key:value`` pair of the ``#`` lines except the sensor descriptions, first
        occurrence kept.
    report : counts of rows kept, skipped and sorted.
    """

    accelerometer: SensorSeries
    gyroscope: SensorSeries
    magnetometer: SensorSeries
    rotation_vector: SensorSeries
    waypoints: Waypoints
    report: AndroidLogReport
    accelerometer_uncalibrated: SensorSeries | None = None
    gyroscope_uncalibrated: SensorSeries | None = None
    magnetometer_uncalibrated: SensorSeries | None = None
    start_time_s: float | None = None
    end_time_s: float | None = None
    phone_model: str | None = None
    header: Mapping[str, str] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        """The file the log was read from."""
        return self.report.path

    @property
    def t0_s(self) -> float:
        """The earliest IMU event time, Unix seconds."""
        firsts = [s.t_s[0] for s in self._imu() if s.n_samples]
        return float(min(firsts))

    @property
    def t1_s(self) -> float:
        """The latest IMU event time, Unix seconds."""
        lasts = [s.t_s[-1] for s in self._imu() if s.n_samples]
        return float(max(lasts))

    def _imu(self) -> tuple[SensorSeries, ...]:
        return (self.accelerometer, self.gyroscope, self.magnetometer, self.rotation_vector)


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
_NAMES_BY_LENGTH: dict[int, list[tuple[int, bytes]]] = {}
for _k, _name in enumerate(_NAMES):
    _NAMES_BY_LENGTH.setdefault(len(_name), []).append((_k, _name.encode()))
_MAX_TYPE_LEN = 64
_MAX_HEADER_LINES = 10_000

_TAB, _LF, _CR, _HASH = 9, 10, 13, ord("#")


# --------------------------------------------------------------------------------------------------
# file access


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


def _load_bytes(path: Path) -> bytes:
    if not path.exists():
        raise RecordingNotFoundError(f"{path}: no such Android sensor log; check the path")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, expected an Android sensor log")
    return read_maybe_gzipped(path)


# --------------------------------------------------------------------------------------------------
# vectorised scanning


@dataclass(frozen=True, slots=True)
class _Scan:
    """Byte positions of the lines and fields of a log."""

    buf: NDArray[np.uint8]
    seps: NDArray[np.int64]  # positions of every tab and newline (a virtual newline ends the file)
    tok_end: NDArray[np.int64]  # seps, minus one where a newline follows a carriage return
    line_sep: NDArray[np.int64]  # (n_lines,) index into seps of each line's newline
    line_start: NDArray[np.int64]  # (n_lines,) byte where each line starts
    n_tabs: NDArray[np.int64]  # (n_lines,) tabs on each line


def _scan(data: bytes) -> _Scan:
    buf = np.frombuffer(data, dtype=np.uint8)
    seps = np.flatnonzero(buf <= _LF)
    kinds = buf[seps]
    if kinds.size and kinds.min() < _TAB:  # other control bytes are part of fields
        keep = kinds >= _TAB
        seps, kinds = seps[keep], kinds[keep]
    if buf.size == 0 or buf[-1] != _LF:  # a virtual newline ends the last line
        seps = np.append(seps, buf.size)
        kinds = np.append(kinds, np.uint8(_LF))
    line_sep = np.flatnonzero(kinds == _LF)
    n_tabs = np.diff(line_sep, prepend=-1) - 1
    line_start = np.empty(line_sep.shape, dtype=np.int64)
    line_start[0] = 0
    line_start[1:] = seps[line_sep[:-1]] + 1
    tok_end = seps.copy()
    nl_pos = seps[line_sep]
    cr = (nl_pos > line_start) & (buf[np.maximum(nl_pos - 1, 0)] == _CR)
    if cr.any():
        tok_end[line_sep[cr]] -= 1
    return _Scan(buf, seps, tok_end, line_sep, line_start, n_tabs)


def _field_strings(scan: _Scan, fields: NDArray[np.int64]) -> tuple[pa.Array, NDArray[np.int64]]:
    """All fields of the file as one zero-copy Arrow string array, valid only at ``fields``.

    Field ``j`` is the text that ends at separator ``seps[j]``; it is element ``2 j`` of the array
    (odd elements are the separators themselves, always null). Returns the array and ``2 * fields``.
    """
    n = scan.seps.shape[0]
    big = scan.buf.size >= 2**31 - 1
    offsets = np.empty(2 * n, dtype=np.int64 if big else np.int32)
    offsets[0] = 0
    offsets[2::2] = scan.seps[:-1] + 1
    offsets[1::2] = scan.tok_end
    offsets[-1] = min(int(offsets[-1]), scan.buf.size)
    valid = np.zeros(2 * n - 1, dtype=bool)
    elements = 2 * fields
    valid[elements] = True
    bitmap = np.packbits(valid, bitorder="little")
    if not big:
        arr = pa.StringArray.from_buffers(
            2 * n - 1, pa.py_buffer(offsets), pa.py_buffer(scan.buf), pa.py_buffer(bitmap)
        )
    else:  # pragma: no cover - logs over 2 GB
        arr = pa.LargeStringArray.from_buffers(
            2 * n - 1, pa.py_buffer(offsets), pa.py_buffer(scan.buf), pa.py_buffer(bitmap)
        )
    return arr, elements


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


def _classify(scan: _Scan, data_lines: NDArray[np.int64]) -> NDArray[np.int16]:
    """Type code of each data line: index into ``_NAMES``, or -1 for an unknown type."""
    buf = scan.buf
    first_tab = scan.line_sep[data_lines] - scan.n_tabs[data_lines]  # index into seps
    t_start = scan.seps[first_tab] + 1
    length = scan.tok_end[first_tab + 1] - t_start
    code = np.full(data_lines.shape[0], -1, dtype=np.int16)
    for n_chars, names in _NAMES_BY_LENGTH.items():
        cand = np.flatnonzero(length == n_chars)
        if cand.size == 0:
            continue
        window = np.ascontiguousarray(buf[t_start[cand, None] + np.arange(n_chars)]).view(f"S{n_chars}")[:, 0]
        for k, name in names:
            code[cand[window == name]] = k
    return code


def _unknown_names(scan: _Scan, data_lines: NDArray[np.int64]) -> dict[str, int]:
    first_tab = scan.line_sep[data_lines] - scan.n_tabs[data_lines]
    t_start = scan.seps[first_tab] + 1
    length = np.minimum(scan.tok_end[first_tab + 1] - t_start, _MAX_TYPE_LEN)
    cols = np.arange(_MAX_TYPE_LEN)
    idx = np.minimum(t_start[:, None] + cols, scan.buf.size - 1)
    tok = np.where(cols < length[:, None], scan.buf[idx], 0).astype(np.uint8)
    names, counts = np.unique(tok.view(f"S{_MAX_TYPE_LEN}").ravel(), return_counts=True)
    out: dict[str, int] = {}
    for name, count in zip(names.tolist(), counts.tolist(), strict=True):
        key = name.decode("utf-8", errors="replace") or "<empty>"
        out[key] = out.get(key, 0) + int(count)
    return out


def _parse_header(
    scan: _Scan, header_lines: NDArray[np.int64]
) -> tuple[dict[str, str], float | None, float | None, str | None]:
    header: dict[str, str] = {}
    for k in header_lines[:_MAX_HEADER_LINES].tolist():
        a = int(scan.line_start[k])
        b = int(scan.tok_end[scan.line_sep[k]])
        text = scan.buf[a:b].tobytes().decode("utf-8", errors="replace")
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
    if not data or (len(data) < 65536 and not data.strip()):
        raise RecordingError(
            f"{p}: the file is empty; expected lines unix_ms<TAB>TYPE_...<TAB>values (an Android sensor log)"
        )
    scan = _scan(data)
    buf = scan.buf
    n_lines = int(scan.line_sep.shape[0])
    line_len = scan.tok_end[scan.line_sep] - scan.line_start
    blank = line_len <= 0
    first_byte = buf[np.minimum(scan.line_start, buf.size - 1)]
    is_header = ~blank & (first_byte == _HASH)
    data_lines = np.flatnonzero(~blank & ~is_header)

    no_tab = scan.n_tabs[data_lines] == 0
    if no_tab.any():
        k = int(data_lines[np.argmax(no_tab)])
        text = buf[scan.line_start[k] : scan.tok_end[scan.line_sep[k]]].tobytes()[:40]
        raise RecordingError(
            f"{p} line {k + 1}: {text.decode('utf-8', errors='replace')!r} has no tab; every data line is "
            "unix_ms<TAB>TYPE_...<TAB>values (is the line truncated?)"
        )

    code = _classify(scan, data_lines)
    counts = np.bincount(code[code >= 0], minlength=len(_NAMES))
    skipped = {_NAMES[k]: int(counts[k]) for k in range(_N_READ, len(_NAMES)) if counts[k]}
    if (code < 0).any():
        for name, c in _unknown_names(scan, data_lines[code < 0]).items():
            skipped[name] = skipped.get(name, 0) + c

    # the numeric fields of every kept line (timestamp then the needed values), type by type
    field_blocks: list[NDArray[np.int64]] = []
    blocks: list[tuple[str, NDArray[np.int64], int]] = []  # (name, line indices, values per line)
    for k, (name, (_, n_values)) in enumerate(_READ.items()):
        lines = data_lines[code == k]
        if lines.size == 0:
            continue
        short = scan.n_tabs[lines] < n_values + 1
        if short.any():
            j = int(lines[np.argmax(short)])
            raise RecordingError(
                f"{p} line {j + 1}: {name} has {int(scan.n_tabs[j]) - 1} value(s), it needs at least "
                f"{n_values}; the line is truncated, drop or repair it"
            )
        first_tab = scan.line_sep[lines] - scan.n_tabs[lines]  # seps index ending the timestamp
        cols = np.r_[0, np.arange(2, n_values + 2)]  # skip field 1, the type name
        field_blocks.append((first_tab[:, None] + cols).ravel())
        blocks.append((name, lines, n_values))

    if not any(name in _IMU_MAIN for name, _, _ in blocks):
        raise RecordingError(
            f"{p}: no accelerometer, gyroscope, magnetometer or rotation-vector rows in {n_lines} line(s); "
            "is it an Android sensor log (unix_ms<TAB>TYPE_...<TAB>values)?"
        )

    fields = np.concatenate(field_blocks)
    strings, elements = _field_strings(scan, fields)
    try:
        parsed = pc.cast(strings, pa.float64())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        bad = _first_unparsable(strings)
        _raise_at(
            p, blocks, int(np.flatnonzero(elements == bad)[0]), f"{_text(strings, bad)!r} is not a number"
        )
    numbers = np.asarray(parsed.to_numpy(zero_copy_only=False), dtype=np.float64)[elements]
    nonfinite = ~np.isfinite(numbers)
    if nonfinite.any():
        bad = int(np.argmax(nonfinite))
        shown = _text(strings, int(elements[bad]))
        _raise_at(p, blocks, bad, f"{shown!r} is not a finite number")

    series: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    sorted_counts: dict[str, int] = {}
    pos = 0
    for name, lines, n_values in blocks:
        m = lines.size * (n_values + 1)
        block = numbers[pos : pos + m].reshape(lines.size, n_values + 1)
        pos += m
        t_s = block[:, 0] / 1000.0
        back = np.diff(t_s) < 0
        if back.any():
            j = int(np.argmax(back)) + 1
            if on_backwards == "error":
                raise RecordingError(
                    f"{p} line {int(lines[j]) + 1}: {name} time goes backwards ({block[j, 0]:.0f} ms after "
                    f"{block[j - 1, 0]:.0f} ms); sort the file or read it with on_backwards='sort'"
                )
            order = np.argsort(t_s, kind="stable")
            sorted_counts[name] = int(np.count_nonzero(order != np.arange(order.size)))
            t_s, block = t_s[order], block[order]
        series[name] = (t_s, block[:, 1:])

    def sensor(name: str) -> SensorSeries | None:
        if name not in series:
            return None
        t_s, v = series[name]
        if name == "TYPE_ROTATION_VECTOR":
            v = _rotation_vector_to_quaternion(v)
        return SensorSeries(t_s, v)

    def main(name: str) -> SensorSeries:
        s = sensor(name)
        return s if s is not None else SensorSeries.empty(4 if name == "TYPE_ROTATION_VECTOR" else 3)

    wp = series.get("TYPE_WAYPOINT", (np.zeros(0), np.zeros((0, 2))))
    header_lines = np.flatnonzero(is_header)
    header, start_s, end_s, model = _parse_header(scan, header_lines)
    report = AndroidLogReport(
        path=p,
        n_lines=n_lines,
        rows_by_type=MappingProxyType({name: int(lines.size) for name, lines, _ in blocks}),
        skipped_by_type=MappingProxyType(skipped),
        n_sorted_by_type=MappingProxyType(sorted_counts),
        n_header_lines=int(header_lines.size),
        n_blank_lines=int(np.count_nonzero(blank)),
    )
    return ImuLog(
        accelerometer=main("TYPE_ACCELEROMETER"),
        gyroscope=main("TYPE_GYROSCOPE"),
        magnetometer=main("TYPE_MAGNETIC_FIELD"),
        rotation_vector=main("TYPE_ROTATION_VECTOR"),
        waypoints=Waypoints(wp[0], wp[1]),
        report=report,
        accelerometer_uncalibrated=sensor("TYPE_ACCELEROMETER_UNCALIBRATED"),
        gyroscope_uncalibrated=sensor("TYPE_GYROSCOPE_UNCALIBRATED"),
        magnetometer_uncalibrated=sensor("TYPE_MAGNETIC_FIELD_UNCALIBRATED"),
        start_time_s=start_s,
        end_time_s=end_s,
        phone_model=model,
        header=MappingProxyType(header),
    )


def _raise_at(
    path: Path, blocks: list[tuple[str, NDArray[np.int64], int]], index: int, what: str
) -> NoReturn:
    """Raise a RecordingError for the number at ``index`` of the gathered numeric fields."""
    pos = 0
    for name, lines, n_values in blocks:
        m = lines.size * (n_values + 1)
        if index < pos + m:
            row, col = divmod(index - pos, n_values + 1)
            field_name = "unix_ms" if col == 0 else f"value {col}"
            raise RecordingError(
                f"{path} line {int(lines[row]) + 1}: {name} {field_name} {what}; fix or drop the line"
            )
        pos += m
    raise RecordingError(f"{path}: {what}")  # pragma: no cover - index always falls in a block


def _rotation_vector_to_quaternion(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 3) Android rotation-vector values to (n, 4) unit quaternions ``(x, y, z, w)``."""
    xyz = v[:, :3]
    w = np.sqrt(np.clip(1.0 - np.sum(xyz**2, axis=1), 0.0, None))
    q = np.c_[xyz, w]
    norm = np.linalg.norm(q, axis=1, keepdims=True)
    return np.asarray(q / np.where(norm > 0, norm, 1.0), dtype=np.float64)


ANDROID_SUFFIXES = (".txt", ".txt.gz", ".log", ".log.gz")


def is_android_log_path(path: str | os.PathLike[str]) -> bool:
    """Whether a file name looks like an Android sensor log (``.txt``/``.log``, plain or gzipped)."""
    name = os.fspath(path).lower()
    return name.endswith(ANDROID_SUFFIXES)
