"""Odometry: phone IMU recordings to walks (pedestrian dead reckoning).

See ``docs/contracts.md`` (``w2m odometry RECORDING --out WALK.csv``) and :mod:`w2m_core.odometry._pdr`
for the method, its parameters and how the step-length constant was calibrated.
"""

from __future__ import annotations

from w2m_core.odometry._pdr import (
    PdrParams,
    Steps,
    detect_steps,
    dominant_axis_rad,
    fixed_stride_walk,
    pdr_steps,
    pdr_walk,
    regularize_headings,
    steps_to_track,
    steps_to_walk,
    weinberg_step_length,
)
from w2m_core.odometry._recording import RecordingWalk, read_recording, recording_to_walk

__all__ = [
    "PdrParams",
    "RecordingWalk",
    "Steps",
    "detect_steps",
    "dominant_axis_rad",
    "fixed_stride_walk",
    "pdr_steps",
    "pdr_walk",
    "read_recording",
    "recording_to_walk",
    "regularize_headings",
    "steps_to_track",
    "steps_to_walk",
    "weinberg_step_length",
]
