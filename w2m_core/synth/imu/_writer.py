"""A writer of Android sensor logs in the Indoor Location Competition text layout."""

from __future__ import annotations

import gzip
import os
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.synth.imu._constants import IMU_DECIMALS, RV_DECIMALS, SIMULATED_PATH, WAYPOINT_DECIMALS
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries

__all__ = ["write_android_log"]

F64 = NDArray[np.float64]
PathLike = str | os.PathLike[str]

# name -> (ImuLog attribute, Android sensor type code, decimals)
_WRITTEN: dict[str, tuple[str, int, int]] = {
    "TYPE_ACCELEROMETER": ("accelerometer", 1, IMU_DECIMALS),
    "TYPE_MAGNETIC_FIELD": ("magnetometer", 2, IMU_DECIMALS),
    "TYPE_GYROSCOPE": ("gyroscope", 4, IMU_DECIMALS),
    "TYPE_ROTATION_VECTOR": ("rotation_vector", 11, RV_DECIMALS),
    "TYPE_MAGNETIC_FIELD_UNCALIBRATED": ("magnetometer_uncalibrated", 14, IMU_DECIMALS),
    "TYPE_GYROSCOPE_UNCALIBRATED": ("gyroscope_uncalibrated", 16, IMU_DECIMALS),
    "TYPE_ACCELEROMETER_UNCALIBRATED": ("accelerometer_uncalibrated", 35, IMU_DECIMALS),
}
_SENSOR_NAMES = {
    1: "Accelerometer",
    2: "Magnetometer",
    4: "Gyroscope",
    11: "Rotation Vector",
    14: "Magnetometer Uncalibrated",
    16: "Gyroscope Uncalibrated",
    35: "Accelerometer Uncalibrated",
}
_HEADER_GROUPS = (
    ("SiteID", "SiteName", "FloorId", "FloorName"),
    ("Brand", "Model", "AndroidName", "APILevel"),
)
_ACCURACY = "3"  # SensorManager.SENSOR_STATUS_ACCURACY_HIGH, as the ILC logs write it


def _to_ms(t_s: F64) -> NDArray[np.int64]:
    return np.asarray(np.round(np.asarray(t_s) * 1000.0), dtype=np.int64)


def _present(log: ImuLog) -> list[tuple[str, SensorSeries, int, int]]:
    """(type name, series, Android type code, decimals) of every non-empty series of ``log``."""
    out = []
    for name, (attr, code, decimals) in _WRITTEN.items():
        s = getattr(log, attr)
        if s is not None and s.n_samples:
            out.append((name, s, code, decimals))
    return out


def _start_end_ms(log: ImuLog) -> tuple[int, int]:
    times = [s.t_s for _, s, _, _ in _present(log)] + [log.waypoints.t_s]
    stamps = np.concatenate([_to_ms(t) for t in times]) if times else np.zeros(0, np.int64)
    first = int(stamps.min()) if stamps.size else 0
    last = int(stamps.max()) if stamps.size else 0
    start = round(log.start_time_s * 1000.0) if log.start_time_s is not None else first
    end = round(log.end_time_s * 1000.0) if log.end_time_s is not None else last
    return int(start), int(end)


def _header_lines(log: ImuLog) -> tuple[list[str], list[str]]:
    """The ``#`` lines before the data and after it."""
    start, end = _start_end_ms(log)
    pairs: dict[str, str] = {k: str(v) for k, v in log.header.items() if k not in ("startTime", "endTime")}
    if log.phone_model and "Brand" not in pairs and "Model" not in pairs:
        brand, _, model = log.phone_model.partition(" ")
        pairs["Brand"] = brand
        if model:
            pairs["Model"] = model
    head = [f"#\tstartTime:{start}"]
    used: set[str] = set()
    for group in _HEADER_GROUPS:
        keys = [k for k in group if k in pairs]
        if keys:
            head.append("#\t" + "\t".join(f"{k}:{pairs[k]}" for k in keys))
            used.update(keys)
    for _, _, code, _ in _present(log):
        head.append(
            f"#\ttype:{code}\tname:walk2map simulated {_SENSOR_NAMES[code]}\tversion:1\tvendor:walk2map"
            "\tresolution:1.0E-7\tpower:0.0\tmaximumRange:1000.0"
        )
    rest = [k for k in pairs if k not in used]
    if rest:
        head.append("#\t" + "\t".join(f"{k}:{pairs[k]}" for k in rest))
    return head, [f"#\tendTime:{end}"]


def report_of(log: ImuLog, path: Path = SIMULATED_PATH) -> AndroidLogReport:
    """The report :func:`~w2m_core.recordings.read_android_log` gives for the file written from ``log``."""
    head, tail = _header_lines(log)
    rows = {name: s.n_samples for name, s, _, _ in _present(log)}
    if log.waypoints.n_points:
        rows["TYPE_WAYPOINT"] = log.waypoints.n_points
    empty: Mapping[str, int] = MappingProxyType({})
    n_header = len(head) + len(tail)
    return AndroidLogReport(
        path=path,
        n_lines=n_header + sum(rows.values()),
        rows_by_type=MappingProxyType(rows),
        skipped_by_type=empty,
        n_sorted_by_type=empty,
        n_header_lines=n_header,
        n_blank_lines=0,
    )


def _lines(name: str, t_s: F64, values: F64, decimals: int, accuracy: bool) -> list[str]:
    v = np.asarray(values, dtype=np.float64) + 0.0  # + 0.0 turns -0.0 into 0.0
    cols = "\t".join(f"{{:.{decimals}f}}" for _ in range(v.shape[1]))
    fmt = f"{{}}\t{name}\t{cols}" + (f"\t{_ACCURACY}" if accuracy else "")
    return [fmt.format(ms, *row) for ms, row in zip(_to_ms(t_s).tolist(), v.tolist(), strict=True)]


def write_android_log(log: ImuLog, path: PathLike) -> Path:
    r"""Write an :class:`~w2m_core.types.ImuLog` as an Android sensor log (ILC layout).

    One line per event, ``unix_ms<TAB>TYPE_...<TAB>values<TAB>accuracy`` (waypoints without the
    accuracy field), all sensors interleaved in time order (stable: at equal times in the order
    accelerometer, magnetometer, gyroscope, rotation vector, the uncalibrated variants, waypoints);
    ``#`` header lines before (``startTime``, the ``Brand``/``Model`` and other header pairs, one
    sensor description per sensor) and ``#\tendTime:...`` last, as in the ILC files. Times are
    rounded to whole milliseconds; values are written with 7 decimals (rotation vector 9,
    waypoints 6). The rotation vector is written as Android's x, y, z (the quaternion's vector part,
    sign chosen so that ``w >= 0``), from which the reader recomputes ``w``. A log from
    :func:`simulate_imu` reads back equal to it up to the last bit or two.

    The file is gzipped when its name ends in ``.gz``, and written to a temporary name in the same
    folder, then renamed into place.

    Parameters
    ----------
    log : the log to write; series may be empty (they are left out), the uncalibrated ones ``None``.
    path : the file to write; its folder must exist.

    Returns
    -------
    The path written.

    Raises
    ------
    InvalidInputError
        If the log has no accelerometer, gyroscope, magnetometer or rotation-vector event (the reader
        would refuse the file), or a series whose values have the wrong number of columns.

    Examples
    --------
    >>> import tempfile
    >>> from w2m_core.recordings import read_android_log
    >>> from w2m_core.synth.imu import simulate_imu
    >>> from w2m_core.types import Walk
    >>> w = Walk(np.arange(0.0, 5.01, 0.1), np.c_[np.arange(0.0, 5.01, 0.1), np.zeros(51)])
    >>> log = simulate_imu(w, np.random.default_rng(1))
    >>> back = read_android_log(write_android_log(log, Path(tempfile.mkdtemp()) / "sim.txt.gz"))
    >>> bool(np.array_equal(back.accelerometer.values, log.accelerometer.values))
    True
    """
    p = Path(path)
    present = _present(log)
    main = {"TYPE_ACCELEROMETER", "TYPE_GYROSCOPE", "TYPE_MAGNETIC_FIELD", "TYPE_ROTATION_VECTOR"}
    if not any(name in main for name, _, _, _ in present):
        raise InvalidInputError(
            "the log has no accelerometer, gyroscope, magnetometer or rotation-vector event; "
            "an Android sensor log needs at least one"
        )
    lines: list[str] = []
    keys: list[NDArray[np.int64]] = []
    for order, (name, s, _, decimals) in enumerate(present):
        values = np.asarray(s.values, dtype=np.float64)
        need = 4 if name == "TYPE_ROTATION_VECTOR" else 6 if name.endswith("_UNCALIBRATED") else 3
        if values.shape[1] != need:
            raise InvalidInputError(f"{name} has {values.shape[1]} value columns, expected {need}")
        if name == "TYPE_ROTATION_VECTOR":
            q = values / np.linalg.norm(values, axis=1, keepdims=True)
            values = np.where(q[:, 3:4] < 0, -q, q)[:, :3]
        lines += _lines(name, s.t_s, values, decimals, accuracy=True)
        keys.append(np.c_[_to_ms(s.t_s), np.full(s.n_samples, order)])
    wp = log.waypoints
    if wp.n_points:
        lines += _lines("TYPE_WAYPOINT", wp.t_s, wp.xy_m, WAYPOINT_DECIMALS, accuracy=False)
        keys.append(np.c_[_to_ms(wp.t_s), np.full(wp.n_points, len(present))])
    k = np.concatenate(keys)
    order_idx = np.lexsort((np.arange(k.shape[0]), k[:, 1], k[:, 0]))
    head, tail = _header_lines(log)
    text = "\n".join([*head, *(lines[i] for i in order_idx.tolist()), *tail]) + "\n"
    data = text.encode("utf-8")
    if p.name.lower().endswith(".gz"):
        data = gzip.compress(data, compresslevel=6, mtime=0)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p
