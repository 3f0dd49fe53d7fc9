"""What a phone recorded: sensor series, surveyed waypoints and the IMU part of a log."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types._arrays import readonly_array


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

    @classmethod
    def _of_readonly(cls, t_s: NDArray[np.float64], values: NDArray[np.float64]) -> SensorSeries:
        """A series of read-only float64 arrays that pass the checks of ``__post_init__``, kept as is.

        Only for arrays over memory that nothing can change (the compiled scanner's ``bytes``).
        """
        series = object.__new__(cls)
        object.__setattr__(series, "t_s", t_s)
        object.__setattr__(series, "values", values)
        return series

    @classmethod
    def _of_checked(cls, t_s: NDArray[np.float64], values: NDArray[np.float64]) -> SensorSeries:
        """A series of float64 arrays already known to pass the checks of ``__post_init__``."""
        series = object.__new__(cls)
        object.__setattr__(series, "t_s", readonly_array(t_s))
        object.__setattr__(series, "values", readonly_array(values))
        return series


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
    """What :func:`w2m_core.recordings.read_android_log` found in a file.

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
