"""Sensor signals on a uniform clock: resampling, zero-phase low-pass, running standard deviation.

Android sensor events arrive at irregular times; dead reckoning works on one uniform time grid at
the accelerometer's median rate, onto which every 3-axis series is linearly interpolated. Arrays are
float64; times in seconds, rates in Hz.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import uniform_filter1d

from w2m_core.errors import InvalidInputError
from w2m_core.types import SensorSeries

__all__ = ["lowpass", "resample_xyz", "running_std", "uniform_time_grid"]


def uniform_time_grid(acc: SensorSeries) -> tuple[NDArray[np.float64], float]:
    """A uniform time grid over a sensor series, at its median sampling rate.

    Parameters
    ----------
    acc : the series (the accelerometer), ``t_s`` non-decreasing, seconds.

    Returns
    -------
    t_s : (n,) seconds, from ``acc.t_s[0]`` in steps of ``1 / rate_hz``, not past ``acc.t_s[-1]``.
    rate_hz : the rate, Hz: one over the median of the positive time differences.

    Raises
    ------
    InvalidInputError
        Fewer than two distinct times.
    """
    dt = np.diff(acc.t_s)
    dt = dt[dt > 0]
    if dt.size == 0:
        raise InvalidInputError("the accelerometer has fewer than two distinct times; cannot detect steps")
    rate_hz = float(1.0 / np.median(dt))
    n = int(np.floor((acc.t_s[-1] - acc.t_s[0]) * rate_hz)) + 1
    return acc.t_s[0] + np.arange(n) / rate_hz, rate_hz


def resample_xyz(t_s: NDArray[np.float64], series: SensorSeries) -> NDArray[np.float64]:
    """(n, 3) the three axes of ``series`` linearly interpolated at the (n,) times ``t_s`` (seconds)."""
    return np.stack([np.interp(t_s, series.t_s, series.values[:, k]) for k in range(3)], axis=1)


def lowpass(x: NDArray[np.float64], rate_hz: float, cutoff_hz: float, order: int = 2) -> NDArray[np.float64]:
    """Zero-phase Butterworth low-pass (``scipy.signal.sosfiltfilt``) of a uniformly sampled signal.

    Parameters
    ----------
    x : (n,) samples at ``rate_hz``.
    rate_hz : sampling rate, Hz.
    cutoff_hz : -3 dB cut-off, Hz (clipped below Nyquist).
    order : filter order.

    Returns
    -------
    (n,) filtered samples; signals shorter than the filter's default padding are filtered with the
    longest padding they allow.
    """
    x = np.asarray(x, dtype=np.float64)
    wn = min(cutoff_hz / (0.5 * rate_hz), 0.99)
    from scipy import signal  # here, not at import: reading a walk file must not pay for scipy.signal

    sos = signal.butter(order, wn, output="sos")
    padlen = min(3 * (2 * sos.shape[0] + 1), max(x.shape[0] - 1, 0))
    return np.asarray(signal.sosfiltfilt(sos, x, padlen=padlen), dtype=np.float64)


def running_std(x: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Running standard deviation over a centred window (edges: the nearest sample repeated).

    Parameters
    ----------
    x : (n,) samples.
    window : window length in samples (at least 1).

    Returns
    -------
    (n,) the standard deviation of the ``window`` samples around each sample.

    Examples
    --------
    >>> running_std(np.zeros(5), 3).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0]
    >>> np.round(running_std(np.array([1.0, -1.0] * 50), 10)[50], 6).item()
    1.0
    """
    x = np.asarray(x, dtype=np.float64)
    w = max(1, int(window))
    mean = uniform_filter1d(x, w, mode="nearest")
    mean_sq = uniform_filter1d(x * x, w, mode="nearest")
    return np.asarray(np.sqrt(np.clip(mean_sq - mean * mean, 0.0, None)), dtype=np.float64)
