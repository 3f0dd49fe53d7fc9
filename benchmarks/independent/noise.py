"""Odometry-like errors: the walk as a phone's dead reckoning would report it.

Model (this generator's own). With the true room-frame positions ``p_k``:

* heading error ``psi_k``: a constant drift rate drawn in +-3 deg/min plus a random walk of
  1.5-3 deg per square-root minute (``psi_0 = 0``);
* dead-reckoned track ``q_0 = p_0``, ``q_k = q_{k-1} + R(psi_k) (p_k - p_{k-1})``;
* walk frame ``w_k = R(rotation) (scale * q_k) + translation + e_k``, with the rotation uniform in
  [0, 360) deg, the translation uniform in +-20 m per axis, a scale error of 1-5 % (either sign)
  and white noise ``e_k`` of 1.5-4 cm sd per axis.
The truth (footprint, doors, furniture) stays in the room frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OdometryErrors:
    """The errors applied to one walk.

    Attributes
    ----------
    rotation_deg : float
        Rotation of the walk frame, degrees counter-clockwise.
    translation_m : tuple of float
        Offset of the walk frame, metres (applied after rotation and scale).
    scale : float
        Scale factor (1 +- 0.01..0.05).
    drift_rate_deg_per_min : float
        Constant part of the heading drift.
    drift_walk_deg_per_sqrt_min : float
        Random-walk strength of the heading drift.
    white_noise_m : float
        Standard deviation of the white position noise, per axis.
    """

    rotation_deg: float
    translation_m: tuple[float, float]
    scale: float
    drift_rate_deg_per_min: float
    drift_walk_deg_per_sqrt_min: float
    white_noise_m: float

    def as_properties(self) -> dict[str, object]:
        """JSON-ready description, with the mapping it stands for."""
        return {
            "odometry_rotation_deg": round(self.rotation_deg, 6),
            "odometry_translation_m": [round(v, 6) for v in self.translation_m],
            "odometry_scale": round(self.scale, 6),
            "odometry_drift_rate_deg_per_min": round(self.drift_rate_deg_per_min, 4),
            "odometry_drift_walk_deg_per_sqrt_min": round(self.drift_walk_deg_per_sqrt_min, 4),
            "odometry_white_noise_m": round(self.white_noise_m, 4),
            "odometry_mapping": "walk = R(rotation) * (scale * drifted_room_xy) + translation + noise",
        }


def draw_errors(rng: np.random.Generator) -> OdometryErrors:
    """Draw one set of odometry errors."""
    sign = 1.0 if rng.random() < 0.5 else -1.0
    return OdometryErrors(
        rotation_deg=float(rng.uniform(0.0, 360.0)),
        translation_m=(float(rng.uniform(-20.0, 20.0)), float(rng.uniform(-20.0, 20.0))),
        scale=float(1.0 + sign * rng.uniform(0.01, 0.05)),
        drift_rate_deg_per_min=float(rng.uniform(-3.0, 3.0)),
        drift_walk_deg_per_sqrt_min=float(rng.uniform(1.5, 3.0)),
        white_noise_m=float(rng.uniform(0.015, 0.04)),
    )


def _rotate(xy_m: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotate points (or displacements) counter-clockwise; ``angle_rad`` scalar or per point."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.column_stack([c * xy_m[:, 0] - s * xy_m[:, 1], s * xy_m[:, 0] + c * xy_m[:, 1]])


def apply_errors(
    rng: np.random.Generator, t_s: np.ndarray, xy_m: np.ndarray, errors: OdometryErrors
) -> np.ndarray:
    """The walk in its own, erroneous frame.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source (drift and white noise).
    t_s : numpy.ndarray
        Sample times, seconds.
    xy_m : numpy.ndarray
        ``(n, 2)`` true positions in the room frame, metres.
    errors : OdometryErrors
        The frame and drift parameters.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` positions in the walk frame, metres.
    """
    dt_min = np.diff(t_s, prepend=t_s[0]) / 60.0
    steps = rng.normal(0.0, 1.0, size=len(t_s)) * np.sqrt(dt_min)
    steps[0] = 0.0
    psi_rad = np.deg2rad(
        errors.drift_rate_deg_per_min * (t_s - t_s[0]) / 60.0
        + errors.drift_walk_deg_per_sqrt_min * np.cumsum(steps)
    )
    disp_m = np.diff(xy_m, axis=0)
    drifted = np.vstack([xy_m[:1], xy_m[:1] + np.cumsum(_rotate(disp_m, psi_rad[1:]), axis=0)])
    walk = _rotate(errors.scale * drifted, np.deg2rad(errors.rotation_deg))
    walk += np.asarray(errors.translation_m)
    walk += rng.normal(0.0, errors.white_noise_m, size=walk.shape)
    return walk
