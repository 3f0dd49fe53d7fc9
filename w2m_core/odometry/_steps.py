"""Step detection and step length: peaks of the vertical acceleration, Weinberg's length model.

Steps (:func:`detect_steps`) are peaks of the low-passed vertical acceleration ``a_up``
(zero-phase Butterworth, :func:`~w2m_core.odometry._signal.lowpass`; :func:`scipy.signal.find_peaks`),
at least ``min_step_interval_s`` apart, that pass three tests:

a. *Adaptive amplitude.* With ``sigma(t)`` the running standard deviation of the filtered ``a_up``
   over ``step_energy_window_s`` (centred), a peak must stand out by a prominence of
   ``clip(step_relative_prominence * sigma, step_floor_prominence_mps2, step_min_prominence_mps2)``
   and reach a height of ``clip(step_relative_peak * sigma, step_floor_peak_mps2,
   step_min_peak_mps2)``. In ordinary walking ``sigma`` is large and the thresholds are the fixed
   ceilings ``step_min_*``; in a quiet stretch (a slow walker) they fall with the signal down to the
   floors, so that a slow walker's small steps count while a small peak among large steps does not.
   A steady sinusoidal gait has ``prominence = 2 sqrt(2) sigma`` and ``height = sqrt(2) sigma``.
b. *Gait periodicity* (only the weak peaks, those under a ceiling): the largest normalised
   autocorrelation of the filtered ``a_up`` over ``step_periodicity_window_s`` centred on the peak,
   at lags from ``min_step_interval_s`` to ``max_step_interval_s``, must reach
   ``step_min_periodicity`` (:func:`gait_periodicity`), as in the walk detection of Rai et al.
   (2012): walking repeats itself step after step, a hand fiddling with a phone does not.
c. *No lone steps*: peaks are grouped into bouts, consecutive peaks at most ``max_step_interval_s``
   apart; bouts of fewer than ``min_bout_steps`` peaks are dropped (a phone taken out of a pocket
   makes one large isolated peak).

The length of a step (:func:`weinberg_step_length`) is ``L = K (a_max - a_min)^(1/4)`` with
``a_max``, ``a_min`` the extremes of the filtered ``a_up`` over the step (Weinberg 2002); ``K`` is
``PdrParams.weinberg_k`` (measured: docs/benchmarks.md).

References
----------
Weinberg, H. "Using the ADXL202 in Pedometer and Personal Navigation Applications." Analog Devices
application note AN-602, 2002.

Rai, A., Chintalapudi, K. K., Padmanabhan, V. N., Sen, R. "Zee: Zero-Effort Crowdsourcing for Indoor
Localization." Proc. MobiCom 2012 (walking detected by the normalised autocorrelation of the
acceleration at the step period).

Brajdic, A., Harle, R. "Walk Detection and Step Counting on Unconstrained Smartphones." Proc. UbiComp
2013 (windowed peak detection and walk detection compared on smartphone recordings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.odometry._params import PdrParams
from w2m_core.odometry._signal import lowpass, running_std

__all__ = ["Steps", "detect_steps", "gait_periodicity", "weinberg_step_length"]


@dataclass(frozen=True, slots=True, eq=False)
class Steps:
    """Detected steps of a recording.

    Attributes
    ----------
    t_s : (m,) float64, seconds, the time of each step (its vertical-acceleration peak).
    length_m : (m,) float64, metres, the length of each step.
    heading_rad : (m,) float64, radians counter-clockwise from the world x axis (east with the
        rotation vector), the direction of each step.
    t_start_s, t_end_s : the span of the recording, seconds.
    """

    t_s: NDArray[np.float64]
    length_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    t_start_s: float
    t_end_s: float

    @property
    def n_steps(self) -> int:
        """Number of steps."""
        return int(self.t_s.shape[0])


def gait_periodicity(
    x: NDArray[np.float64],
    index: NDArray[np.int64],
    rate_hz: float,
    window_s: float,
    min_lag_s: float,
    max_lag_s: float,
) -> NDArray[np.float64]:
    """Gait periodicity at samples of a signal: the best normalised autocorrelation around each.

    For each ``i`` in ``index``, ``x`` over the window of ``window_s`` centred on ``i`` (cut at the
    ends of the signal), minus its mean, gives ``y``; the result is
    ``max_L sum_t y[t] y[t + L] / sqrt(sum_t y[t]^2 sum_t y[t + L]^2)`` over lags ``L`` from
    ``min_lag_s`` to ``max_lag_s`` (sums over the overlap), as in Rai et al. (2012). A periodic
    signal whose period lies in the lag range scores near 1; noise scores near 0.

    Parameters
    ----------
    x : (n,) uniformly sampled signal.
    index : (m,) sample indices in ``[0, n)``.
    rate_hz : sampling rate, Hz.
    window_s : window length, seconds.
    min_lag_s, max_lag_s : lag range, seconds (the step periods to look for).

    Returns
    -------
    (m,) periodicity in [-1, 1]; -1 where the window is too short for the lags or constant.

    Examples
    --------
    >>> t = np.arange(0.0, 10.0, 0.02)
    >>> idx = np.array([250])
    >>> float(np.round(gait_periodicity(np.sin(2 * np.pi * 2.0 * t), idx, 50.0, 3.0, 0.3, 1.0)[0], 6))
    1.0
    >>> gait_periodicity(np.zeros(500), idx, 50.0, 3.0, 0.3, 1.0).tolist()
    [-1.0]
    """
    x = np.asarray(x, dtype=np.float64)
    idx = np.asarray(index, dtype=np.int64)
    half = max(1, round(0.5 * window_s * rate_hz))
    lo_lag = max(1, round(min_lag_s * rate_hz))
    hi_lag = max(lo_lag, round(max_lag_s * rate_hz))
    from scipy import signal  # not at import (see _signal.lowpass)

    out = np.full(idx.shape[0], -1.0)
    for j, i in enumerate(idx.tolist()):
        y = x[max(0, i - half) : i + half + 1]
        y = y - y.mean()
        n = y.shape[0]
        top = min(hi_lag, n - 2)
        if top < lo_lag:
            continue
        lags = np.arange(lo_lag, top + 1)
        corr = signal.correlate(y, y, mode="full")[n - 1 + lags]  # sum_t y[t + L] y[t]
        energy = np.r_[0.0, np.cumsum(y * y)]
        den = np.sqrt(energy[n - lags] * (energy[n] - energy[lags]))
        ok = den > 1e-12 * max(float(energy[n]), 1e-300)
        if ok.any():
            out[j] = float(np.max(corr[ok] / den[ok]))
    return np.asarray(np.clip(out, -1.0, 1.0), dtype=np.float64)


def detect_steps(
    acc_up_mps2: NDArray[np.float64],
    rate_hz: float,
    params: PdrParams = PdrParams(),
) -> NDArray[np.int64]:
    """Step indices: peaks of the low-passed vertical acceleration, with adaptive thresholds.

    The three tests of the module docstring (a, b, c): an amplitude threshold that follows the running
    standard deviation of the signal between a floor and the fixed ``step_min_*`` thresholds, a
    gait-periodicity test for the peaks under the fixed thresholds, and no walking bout of fewer
    than ``min_bout_steps`` peaks.

    Parameters
    ----------
    acc_up_mps2 : (n,) vertical acceleration without gravity, m/s^2, uniformly sampled.
    rate_hz : sampling rate, Hz.
    params : the low-pass (``lowpass_hz``, ``lowpass_order``) and step-detection fields
        (``min_step_interval_s``, ``max_step_interval_s``, ``step_*``, ``min_bout_steps``) are used.

    Returns
    -------
    (m,) int64 sample indices of the steps, increasing.

    Examples
    --------
    >>> t = np.arange(0, 10, 0.02)
    >>> len(detect_steps(2.0 * np.sin(2 * np.pi * 2.0 * t), 50.0))
    20
    >>> len(detect_steps(-0.4 * np.cos(2 * np.pi * 1.2 * t), 50.0))  # a slow walker's small steps
    12
    >>> len(detect_steps(np.zeros(500), 50.0))
    0
    """
    p = params
    a = np.asarray(acc_up_mps2, dtype=np.float64)
    if a.shape[0] < 3:
        return np.zeros(0, dtype=np.int64)
    f = lowpass(a, rate_hz, p.lowpass_hz, p.lowpass_order)
    distance = max(1, round(p.min_step_interval_s * rate_hz))
    from scipy import signal

    peaks, props = signal.find_peaks(
        f, height=p.step_floor_peak_mps2, distance=distance, prominence=p.step_floor_prominence_mps2
    )
    prominence = np.asarray(props["prominences"], dtype=np.float64)
    # a. adaptive amplitude: thresholds follow the local signal energy, between floor and ceiling
    sigma = running_std(f, 2 * round(0.5 * p.step_energy_window_s * rate_hz) + 1)[peaks]
    min_prom = np.clip(
        p.step_relative_prominence * sigma, p.step_floor_prominence_mps2, p.step_min_prominence_mps2
    )
    min_height = np.clip(p.step_relative_peak * sigma, p.step_floor_peak_mps2, p.step_min_peak_mps2)
    keep = (prominence >= min_prom) & (f[peaks] >= min_height)
    peaks, prominence = peaks[keep], prominence[keep]
    # b. weak peaks must belong to a periodic gait
    weak = (prominence < p.step_min_prominence_mps2) | (f[peaks] < p.step_min_peak_mps2)
    if weak.any() and p.step_min_periodicity > -1.0:
        psi = gait_periodicity(
            f, peaks[weak], rate_hz, p.step_periodicity_window_s, p.min_step_interval_s, p.max_step_interval_s
        )
        keep = np.ones(peaks.shape[0], dtype=bool)
        keep[weak] = psi >= p.step_min_periodicity
        peaks = peaks[keep]
    # c. no walking bout of fewer than min_bout_steps peaks
    if peaks.size and p.min_bout_steps > 1:
        bout = np.r_[0, np.cumsum(np.diff(peaks) > p.max_step_interval_s * rate_hz)]
        peaks = peaks[np.bincount(bout)[bout] >= p.min_bout_steps]
    return np.asarray(peaks, dtype=np.int64)


def weinberg_step_length(
    a_max_mps2: NDArray[np.float64] | float, a_min_mps2: NDArray[np.float64] | float, k: float
) -> NDArray[np.float64]:
    """Weinberg's step length ``L = K (a_max - a_min)^(1/4)``.

    Parameters
    ----------
    a_max_mps2, a_min_mps2 : (m,) the largest and smallest vertical acceleration over each step, m/s^2.
    k : the model constant ``K``, metres per (m/s^2)^(1/4).

    Returns
    -------
    (m,) step lengths, metres.

    Examples
    --------
    >>> float(weinberg_step_length(8.0, -8.0, 0.5)[()])
    1.0
    """
    span = np.clip(
        np.asarray(a_max_mps2, dtype=np.float64) - np.asarray(a_min_mps2, dtype=np.float64), 0, None
    )
    return np.asarray(k * span**0.25, dtype=np.float64)
