"""Constants shared by the IMU simulator and the Android log writer."""

from __future__ import annotations

from pathlib import Path

__all__ = ["GRAVITY_MPS2", "SIMULATED_PATH"]

GRAVITY_MPS2 = 9.80665
"""Standard gravity, m/s^2."""
SIMULATED_PATH = Path("<simulated>")
"""The ``report.path`` of a simulated log."""

IMU_DECIMALS = 7  # accelerometer, gyroscope, magnetometer (and their uncalibrated variants)
RV_DECIMALS = 9  # rotation vector x, y, z
WAYPOINT_DECIMALS = 6
