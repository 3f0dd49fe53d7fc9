"""Random and smooth signals of the IMU model: slow variations, hand fiddling, minimum-jerk moves.

References
----------
Flash, T., Hogan, N. "The coordination of arm movements: an experimentally confirmed mathematical
model." Journal of Neuroscience 5(7), 1985 (the minimum-jerk profile).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from w2m_core.synth._noise import gauss_markov

F64 = NDArray[np.float64]


def ou(rng: np.random.Generator, n: int, std: float, corr_s: float, dt_s: float) -> F64:
    """(n,) stationary first-order Gauss-Markov process sampled every ``dt_s``."""
    return gauss_markov(rng, n, 1, std, corr_s, dt_s)[:, 0]


def sines(
    rng: np.random.Generator, tau_s: F64, std: float, band_hz: tuple[float, float], n_sines: int = 6
) -> F64:
    """(n,) a sum of ``n_sines`` sinusoids with random frequencies in ``band_hz``, standard deviation ``std``."""
    if std <= 0:
        return np.zeros_like(tau_s)
    f = rng.uniform(*band_hz, n_sines)
    ph = rng.uniform(0.0, 2 * math.pi, n_sines)
    a = std * math.sqrt(2.0 / n_sines)
    return np.asarray(
        a * np.sin(2 * math.pi * f[None, :] * tau_s[:, None] + ph).sum(axis=1), dtype=np.float64
    )


def min_jerk(u: F64) -> tuple[F64, F64]:
    """Minimum-jerk position ``10u^3 - 15u^4 + 6u^5`` and its second derivative in ``u``, ``u`` clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5, 60 * u - 180 * u**2 + 120 * u**3
