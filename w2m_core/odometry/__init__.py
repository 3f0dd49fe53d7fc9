"""Odometry: phone IMU recordings to walks (pedestrian dead reckoning).

See ``docs/contracts.md`` (``w2m odometry RECORDING --out WALK.csv``). The method, stage by stage:
:mod:`w2m_core.odometry._pipeline` (the composition), ``_signal`` (uniform clock, filters),
``_orientation`` (rotation vector or gyroscope to vertical acceleration and heading), ``_steps``
(step detection, Weinberg step length), ``_heading`` (Manhattan regularisation), ``_track``
(integration into a walk), ``_params`` (:class:`PdrParams`) and ``_recording`` (any recording to a
walk).
"""

from __future__ import annotations

from w2m_core.odometry._heading import dominant_axis_rad, regularize_headings
from w2m_core.odometry._params import PdrParams
from w2m_core.odometry._pipeline import fixed_stride_walk, pdr_steps, pdr_walk
from w2m_core.odometry._recording import RecordingWalk, read_recording, recording_to_walk
from w2m_core.odometry._signal import lowpass, running_std
from w2m_core.odometry._steps import Steps, detect_steps, gait_periodicity, weinberg_step_length
from w2m_core.odometry._track import steps_to_track, steps_to_walk

__all__ = [
    "PdrParams",
    "RecordingWalk",
    "Steps",
    "detect_steps",
    "dominant_axis_rad",
    "fixed_stride_walk",
    "gait_periodicity",
    "lowpass",
    "pdr_steps",
    "pdr_walk",
    "read_recording",
    "recording_to_walk",
    "regularize_headings",
    "running_std",
    "steps_to_track",
    "steps_to_walk",
    "weinberg_step_length",
]
