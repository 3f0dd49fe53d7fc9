"""Steps to a walk: integrating step lengths along headings into a timed planar track.

Two integrations, both starting at the origin:

- :func:`steps_to_track` (the default of :func:`~w2m_core.odometry.pdr_walk`): each step's length is
  spread evenly over the grid samples since the previous step (at most ``spread_s`` before the step's
  peak) and integrated along the heading of every sample, so that the walk turns where the walker
  turned rather than in a chord from one step to the next; the track is then sampled at ``rate_hz``.
- :func:`steps_to_walk`: one sample per step at its peak time, moved by the step's length along the
  step's heading.

Inputs: :class:`~w2m_core.odometry.Steps` (times in seconds, lengths in metres, headings in radians
counter-clockwise from the world x axis); output: a :class:`~w2m_core.types.Walk` (``t_s`` seconds
on the recording's clock, ``xy_m`` metres).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.odometry._steps import Steps
from w2m_core.types import Walk

__all__ = ["steps_to_track", "steps_to_walk"]


def steps_to_walk(steps: Steps, heading_rad: NDArray[np.float64] | None = None) -> Walk:
    """Integrate steps into a walk.

    Parameters
    ----------
    steps : the steps.
    heading_rad : (m,) headings to use instead of ``steps.heading_rad``.

    Returns
    -------
    :class:`~w2m_core.types.Walk`: the origin at ``steps.t_start_s``, one sample per step at its time,
    and the last position again at ``steps.t_end_s`` (when later than the last step).
    """
    h = steps.heading_rad if heading_rad is None else np.asarray(heading_rad, dtype=np.float64)
    d = steps.length_m[:, None] * np.c_[np.cos(h), np.sin(h)]
    xy = np.vstack([np.zeros((1, 2)), np.cumsum(d, axis=0)])
    t = np.r_[steps.t_start_s, steps.t_s]
    keep = np.r_[True, np.diff(t) > 0]
    t, xy = t[keep], xy[keep]
    if steps.t_end_s > t[-1] or t.shape[0] < 2:
        t = np.r_[t, max(steps.t_end_s, t[-1] + 1e-3)]
        xy = np.vstack([xy, xy[-1:]])
    return Walk(t, xy)


def steps_to_track(
    steps: Steps,
    t_s: NDArray[np.float64],
    heading_rad: NDArray[np.float64],
    spread_s: float,
    rate_hz: float = 10.0,
) -> Walk:
    """Integrate steps into a walk along a heading that changes within each step.

    Step ``i`` (peak at ``t_i``) moves the walker by its length, spread evenly over the samples of
    ``t_s`` in ``(max(t_{i-1}, t_i - spread_s), t_i]`` (the first step: ``(t_0 - spread_s, t_0]``),
    each sample's share in the direction ``heading_rad`` has at that sample. A turn taken during a
    step, or during steps the detector missed, is then followed instead of cut by a chord; a pause
    longer than ``spread_s`` stays still. On the full grid the path length is the sum of the step
    lengths (the chords of a coarser ``rate_hz`` cut it a little on turns).

    Parameters
    ----------
    steps : the steps; every ``steps.t_s`` must be one of ``t_s``.
    t_s : (n,) increasing uniform time grid, seconds.
    heading_rad : (n,) heading at each time of ``t_s``, radians counter-clockwise from x.
    spread_s : the longest time a step's displacement is spread over, seconds (> 0).
    rate_hz : sampling rate of the returned walk, Hz.

    Returns
    -------
    :class:`~w2m_core.types.Walk` from the origin at ``t_s[0]``: every
    ``max(1, round(grid rate / rate_hz))``-th grid sample, the last one, and the last position again
    at ``steps.t_end_s`` when that is later.

    Raises
    ------
    InvalidInputError
        Shapes differ, ``spread_s`` or ``rate_hz`` is not positive, or a step time is not on the grid.

    Examples
    --------
    A step of 1 m while the heading turns from east to north, on a 10 Hz grid (one sample per step
    would put its end at ``(0.707, 0.707)``):

    >>> t = np.arange(11) / 10.0
    >>> h = np.linspace(0.0, np.pi / 2, 11)
    >>> s = Steps(np.array([1.0]), np.array([1.0]), np.array([np.pi / 4]), 0.0, 1.0)
    >>> w = steps_to_track(s, t, h, spread_s=1.0)
    >>> round(w.length_m, 6), np.round(w.xy_m[-1], 3).tolist()
    (1.0, [0.585, 0.685])
    """
    t = np.asarray(t_s, dtype=np.float64)
    h = np.asarray(heading_rad, dtype=np.float64)
    if t.ndim != 1 or h.shape != t.shape or t.shape[0] < 2:
        raise InvalidInputError(f"t_s {t.shape} and heading_rad {h.shape} must be the same (n,) with n >= 2")
    if not (spread_s > 0 and rate_hz > 0):
        raise InvalidInputError(f"spread_s={spread_s}, rate_hz={rate_hz}; both must be positive")
    dt = float(np.median(np.diff(t)))
    speed = np.zeros_like(t)  # metres per grid sample
    if steps.n_steps:
        peaks = np.searchsorted(t, steps.t_s)
        if np.any(peaks >= t.shape[0]) or not np.allclose(t[np.minimum(peaks, t.shape[0] - 1)], steps.t_s):
            raise InvalidInputError(
                "every step time must be a time of t_s (steps from pdr_steps on this grid)"
            )
        width = max(1, round(spread_s / dt))
        prev = np.r_[peaks[0] - width, peaks[:-1]]
        start = np.maximum(np.maximum(prev, peaks - width), -1) + 1  # first sample of each step
        count = peaks - start + 1
        owner = np.repeat(np.arange(steps.n_steps), count)
        index = np.concatenate(
            [np.arange(a, b + 1) for a, b in zip(start.tolist(), peaks.tolist(), strict=True)]
        )
        speed[index] = (steps.length_m / count)[owner]
    d = speed[:, None] * np.c_[np.cos(h), np.sin(h)]
    xy = np.vstack([np.zeros((1, 2)), np.cumsum(d[1:], axis=0)])  # sample 0 is the origin
    xy[1:] += d[0]
    xy -= xy[0]
    k = max(1, round(1.0 / (dt * rate_hz)))
    keep = np.arange(0, t.shape[0], k)
    if keep[-1] != t.shape[0] - 1:
        keep = np.r_[keep, t.shape[0] - 1]
    t_out, xy_out = t[keep], xy[keep]
    if steps.t_end_s > t_out[-1]:  # the recording goes on past the grid's last sample: standing there
        t_out, xy_out = np.r_[t_out, steps.t_end_s], np.vstack([xy_out, xy_out[-1:]])
    return Walk(t_out, xy_out)
