"""The header of an Android sensor log, and the :class:`ImuLog` and report that both readers return.

Header lines start with ``#`` and carry tab-separated ``key:value`` pairs (``startTime``, ``Brand``,
``Model``, ``endTime`` ...); sensor description lines (a ``type:`` pair) are left out.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from w2m_core.recordings._android_names import _MAX_HEADER_LINES
from w2m_core.types import AndroidLogReport, ImuLog, SensorSeries, Waypoints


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


def _report(
    path: Path,
    n_lines: int,
    rows_by_type: dict[str, int],
    skipped: dict[str, int],
    sorted_counts: dict[str, int],
    n_header_lines: int,
    n_blank_lines: int,
) -> AndroidLogReport:
    """The :class:`AndroidLogReport` of a log read, its mappings made read-only."""
    return AndroidLogReport(
        path=path,
        n_lines=n_lines,
        rows_by_type=MappingProxyType(rows_by_type),
        skipped_by_type=MappingProxyType(skipped),
        n_sorted_by_type=MappingProxyType(sorted_counts),
        n_header_lines=n_header_lines,
        n_blank_lines=n_blank_lines,
    )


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
