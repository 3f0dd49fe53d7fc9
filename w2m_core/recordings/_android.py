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

Two readers share this contract. The compiled one-pass scanner (:mod:`._android_compiled`, over the
C extension ``_android_scan``) reads the well-formed files and declines every other one; the
vectorised numpy and Arrow reader (:mod:`._android_vectorised`) then reads it: it names each error,
or sorts. Without the compiled scanner the vectorised reader reads every file, to the same bits but
more slowly (measured: docs/benchmarks.md). The readers' private entry points (``_read_compiled``,
``_read_vectorised``, ``_load_bytes``, ``_android_scan``) are re-exported here for the tests and
benchmarks that compare the two.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

from w2m_core.errors import RecordingError
from w2m_core.recordings._android_bytes import _load_bytes as _load_bytes
from w2m_core.recordings._android_compiled import _android_scan as _android_scan
from w2m_core.recordings._android_compiled import _read_compiled as _read_compiled
from w2m_core.recordings._android_vectorised import _read_vectorised as _read_vectorised
from w2m_core.types import ImuLog

__all__ = [
    "ANDROID_SUFFIXES",
    "is_android_log_path",
    "read_android_log",
]

PathLike = str | os.PathLike[str]

ANDROID_SUFFIXES = (".txt", ".txt.gz", ".log", ".log.gz")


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


def is_android_log_path(path: str | os.PathLike[str]) -> bool:
    """Whether a file name looks like an Android sensor log (``.txt``/``.log``, plain or gzipped)."""
    name = os.fspath(path).lower()
    return name.endswith(ANDROID_SUFFIXES)
