"""Manhattan heading regularisation: pull headings near a walk's dominant axes onto them.

Indoor walks mostly follow two perpendicular directions. The dominant axis of a set of headings,
modulo 90 degrees, is the argument of ``sum w exp(4 i theta)`` divided by 4
(:func:`dominant_axis_rad`); each heading within a threshold of one of the four axes is pulled toward
it by a fraction of its deviation (:func:`regularize_headings`; 1 snaps), a heuristic drift
elimination in the spirit of Borenstein et al. (2009). Angles in radians, counter-clockwise from x.

References
----------
Borenstein, J., Ojeda, L., Kwanmuang, S. "Heuristic Reduction of Gyro Drift in IMU-based Personnel
Tracking Systems." Journal of Navigation 62(1), 2009.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["dominant_axis_rad", "regularize_headings"]


def dominant_axis_rad(heading_rad: NDArray[np.float64], weight: NDArray[np.float64] | None = None) -> float:
    """The dominant axis of a set of headings, modulo 90 degrees.

    The argument of ``sum w exp(4 i theta)``, divided by 4, in ``[-pi/4, pi/4)``.

    Parameters
    ----------
    heading_rad : (m,) headings, radians.
    weight : (m,) non-negative weights (e.g. step lengths); uniform by default.

    Returns
    -------
    The axis angle, radians; the four axes are it plus multiples of ``pi/2``.
    """
    h = np.asarray(heading_rad, dtype=np.float64)
    w = np.ones_like(h) if weight is None else np.asarray(weight, dtype=np.float64)
    return float(np.arctan2(np.sum(w * np.sin(4 * h)), np.sum(w * np.cos(4 * h))) / 4.0)


def regularize_headings(
    heading_rad: NDArray[np.float64],
    axis_rad: float | None = None,
    threshold_deg: float = 15.0,
    strength: float = 1.0,
    weight: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Manhattan heading regularisation: pull headings near a dominant axis onto it.

    With ``d`` the signed deviation of a heading from its nearest axis (``axis_rad + k pi/2``),
    headings with ``|d| <= threshold`` become ``heading - strength * d``; the others are unchanged.

    Parameters
    ----------
    heading_rad : (m,) headings, radians.
    axis_rad : the axis, radians; estimated with :func:`dominant_axis_rad` when ``None``.
    threshold_deg : largest deviation that is pulled, degrees.
    strength : fraction of the deviation removed, in [0, 1] (1 snaps).
    weight : (m,) weights for estimating the axis (e.g. step lengths).

    Returns
    -------
    (m,) regularised headings, radians.

    Examples
    --------
    >>> h = np.deg2rad([3.0, 30.0, 92.0])
    >>> np.round(np.rad2deg(regularize_headings(h, axis_rad=0.0)), 6).tolist()
    [0.0, 30.0, 90.0]
    """
    h = np.asarray(heading_rad, dtype=np.float64)
    if h.size == 0:
        return h.copy()
    axis = dominant_axis_rad(h, weight) if axis_rad is None else float(axis_rad)
    quarter = np.pi / 2
    d = np.mod(h - axis + quarter / 2, quarter) - quarter / 2
    near = np.abs(d) <= np.deg2rad(threshold_deg)
    return np.asarray(np.where(near, h - strength * d, h), dtype=np.float64)
