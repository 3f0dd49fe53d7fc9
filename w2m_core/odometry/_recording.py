"""Any supported recording to a walk: trajectory files as they are, IMU logs through PDR."""

from __future__ import annotations

import os

from w2m_core.odometry._pdr import PdrParams, pdr_walk
from w2m_core.recordings import is_android_log_path, read_android_log, read_walk
from w2m_core.types import Walk


def recording_to_walk(path: str | os.PathLike[str], params: PdrParams = PdrParams()) -> Walk:
    """The walk of one recording.

    A walk CSV / Parquet file is read as it is (see :func:`w2m_core.recordings.read_walk`); an Android
    sensor log (``.txt`` or ``.txt.gz``) goes through pedestrian dead reckoning (:func:`pdr_walk`);
    its ``TYPE_WAYPOINT`` rows are ground truth and never feed the odometry.

    Raises
    ------
    RecordingError
        Naming the file (and the line) when it cannot be read.
    """
    if is_android_log_path(path):
        return pdr_walk(read_android_log(path), params)
    return read_walk(path)
