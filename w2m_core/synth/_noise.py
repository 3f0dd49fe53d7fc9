"""Correlated noise shared by the odometry-error model and the IMU simulator."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.signal import lfilter

F64 = NDArray[np.float64]


def gauss_markov(
    rng: np.random.Generator, n: int, n_series: int, std: float, corr_s: float, dt_s: float
) -> F64:
    """Stationary first-order Gauss-Markov noise: ``y[k] = a y[k-1] + w[k]`` with ``a = exp(-dt / tau)``.

    The innovations ``w`` have the standard deviation ``std sqrt(1 - a^2)`` and the start value is drawn
    from the stationary law, so every sample has the standard deviation ``std`` and the correlation
    ``a^m`` at a lag of ``m`` samples.

    Parameters
    ----------
    rng : random generator; draws all innovations (n, n_series) first, then the n_series start values.
    n : samples per series.
    n_series : independent series (columns).
    std : standard deviation of every sample; 0 gives zeros (and draws nothing).
    corr_s : correlation time ``tau``, seconds; 0 or less gives white noise.
    dt_s : sampling interval, seconds.

    Returns
    -------
    (n, n_series) float64.
    """
    if std <= 0 or n == 0:
        return np.zeros((n, n_series))
    if corr_s <= 0:
        return rng.normal(0.0, std, (n, n_series))
    a = math.exp(-dt_s / corr_s)
    x = rng.normal(0.0, std * math.sqrt(1 - a * a), (n, n_series))
    y0 = rng.normal(0.0, std, n_series)
    out = np.empty((n, n_series))
    for k in range(n_series):
        out[:, k] = lfilter([1.0], [1.0, -a], x[:, k], zi=[a * y0[k]])[0]
    return out
