"""Any supported recording to a walk: read, validate, trim, and (for IMU logs) dead reckoning."""

from __future__ import annotations

import os
from dataclasses import dataclass

from w2m_core.errors import InvalidInputError
from w2m_core.odometry._params import PdrParams
from w2m_core.odometry._pipeline import pdr_steps, pdr_walk
from w2m_core.recordings import (
    TrimParams,
    TrimReport,
    ValidationReport,
    is_android_log_path,
    is_imu_table,
    read_android_log,
    read_imu_table,
    read_walk,
    trim_imu,
    trim_walk,
    validate_imu,
    validate_walk,
)
from w2m_core.types import FramedWalk, Walk, WalkFrame


@dataclass(frozen=True, slots=True, eq=False)
class RecordingWalk:
    """The walk of one recording and what was found and done on the way.

    Attributes
    ----------
    walk : the trimmed walk, ``t_s`` on the recording's clock.
    kind : ``"imu"`` (an Android log or an IMU table, through PDR) or ``"trajectory"`` (a walk file).
    validation : warnings and rates of the raw recording.
    trim : how much standing still was cut at each end (None when trimming was off).
    format : ``"android-log"``, ``"imu-table"`` or ``"walk"``.
    frame : what is known of the walk's frame (:class:`~w2m_core.types.WalkFrame`): north-up for
        dead reckoning headed by the Android rotation vector or an IMU table's orientation
        quaternion, and for walk files of ``lon_deg, lat_deg``, which also carry their anchor (the
        WGS84 point at the frame's origin, :mod:`w2m_core.geo`); neither for walk files in local
        metres and for gyroscope-only headings, whose rotation is arbitrary. Its ``to_room`` is the
        identity: a recording is not yet placed in a room.
    """

    walk: Walk
    kind: str
    validation: ValidationReport
    trim: TrimReport | None
    format: str = "walk"
    frame: WalkFrame = WalkFrame()

    @property
    def framed_walk(self) -> FramedWalk:
        """The walk with its frame, as planning takes it (:func:`w2m_core.pipeline.plan_walks`)."""
        return FramedWalk(self.walk, self.frame)


def read_recording(
    path: str | os.PathLike[str],
    pdr: PdrParams = PdrParams(),
    trim: TrimParams | None = None,
    *,
    trim_trajectory: bool = True,
) -> RecordingWalk:
    """Read a recording, validate it, trim the standing-still start and end, and make it a walk.

    A walk CSV / Parquet file is read as it is (:func:`w2m_core.recordings.read_walk`); an Android
    sensor log (``.txt`` or ``.txt.gz``) or a walk2map IMU table (CSV / Parquet with the
    ``acc_x_mps2 ...`` columns, told apart from a walk file by its header) is validated and trimmed
    on its accelerometer activity, then goes through pedestrian dead reckoning (:func:`pdr_walk`);
    an Android log's ``TYPE_WAYPOINT`` rows are ground truth and never feed the odometry.
    ``trim_trajectory=False`` trims IMU recordings only. With ``trim`` (a :class:`~w2m_core.recordings.TrimParams`), the
    standing-still start and end are cut; by default (None) the whole recording is kept, because on
    our measured-like test walks trimming cost door F1 (docs/benchmarks.md): walkers slow down at the
    door, so a speed threshold also cuts the approach to it.

    Raises
    ------
    RecordingError
        Naming the file (and the line) when it cannot be read.
    InvalidInputError
        When the recording is too short or too still to be a walk, or (IMU) dead reckoning finds too
        few steps for one.
    """
    android = is_android_log_path(path)
    if android or is_imu_table(path):
        log = read_android_log(path) if android else read_imu_table(path)
        report = validate_imu(log)
        cut = None
        if trim is not None:
            log, cut = trim_imu(log, trim)
        walk = pdr_walk(log, pdr)
        try:
            validate_walk(walk)
        except InvalidInputError as exc:
            raise InvalidInputError(
                f"{os.fspath(path)}: dead reckoning found {pdr_steps(log, pdr).n_steps} steps and {exc}; "
                "was the phone carried through the room?"
            ) from exc
        north_up = pdr.use_rotation_vector and log.rotation_vector.n_samples >= 2
        fmt = "android-log" if android else "imu-table"
        return RecordingWalk(walk, "imu", report, cut, fmt, WalkFrame(north_up=north_up))
    walk, read_report = read_walk(path, return_report=True)
    report = validate_walk(walk)
    cut = None
    if trim is not None and trim_trajectory:
        walk, cut = trim_walk(walk, trim)
    anchor = read_report.anchor
    return RecordingWalk(walk, "trajectory", report, cut, "walk", WalkFrame(anchor is not None, anchor))


def recording_to_walk(
    path: str | os.PathLike[str], params: PdrParams = PdrParams(), trim: TrimParams | None = None
) -> Walk:
    """The validated (and, with ``trim``, trimmed) walk of one recording (see :func:`read_recording`)."""
    return read_recording(path, params, trim).walk
