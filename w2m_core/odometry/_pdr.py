"""Pedestrian dead reckoning (PDR) from a phone's IMU: steps, step lengths, headings, a walk.

The pipeline of :func:`pdr_walk`:

1. **Orientation.** The Android rotation vector (a unit quaternion rotating device-frame vectors into
   the world frame, x east, y north, z up) interpolated at the accelerometer times. Without rotation
   vector events the fallback is a tilt-compensated gyroscope: the up direction in the device frame
   is the low-passed accelerometer (gravity), the heading rate is the gyroscope's component along it,
   integrated from heading 0 (so the walk's rotation is arbitrary; drift is not corrected).
2. **Vertical acceleration** ``a_up = (R a)_z - g`` on a uniform time grid at the accelerometer's
   median rate, low-passed (zero-phase Butterworth, :func:`scipy.signal.sosfiltfilt`).
3. **Steps** (:func:`detect_steps`): peaks of the filtered ``a_up`` (:func:`scipy.signal.find_peaks`),
   at least ``min_step_interval_s`` apart, that pass three tests:

   a. *Adaptive amplitude.* With ``sigma(t)`` the running standard deviation of the filtered
      ``a_up`` over ``step_energy_window_s`` (centred), a peak must stand out by a prominence of
      ``clip(step_relative_prominence * sigma, step_floor_prominence_mps2, step_min_prominence_mps2)``
      and reach a height of ``clip(step_relative_peak * sigma, step_floor_peak_mps2,
      step_min_peak_mps2)``. In ordinary walking ``sigma`` is large and these are the fixed
      thresholds ``step_min_*`` (1.0 m/s^2); in a quiet stretch (a slow walker) they fall with the
      signal, down to the floors, so that the small steps of a slow walk count while a small peak
      among large steps (the closing step before a stop, a shuffle while turning on the spot) does
      not. A steady sinusoidal gait has ``prominence = 2 sqrt(2) sigma`` and ``height = sqrt(2)
      sigma``; the factors 1.5 and 1.0 ask for about half and 70 % of that.
   b. *Gait periodicity* (only the weak peaks, those under a fixed threshold): the largest
      normalised autocorrelation of the filtered ``a_up`` over ``step_periodicity_window_s``
      centred on the peak, at lags from ``min_step_interval_s`` to ``max_step_interval_s`` (a
      cadence of 1.0-3.3 Hz), must reach ``step_min_periodicity`` (:func:`gait_periodicity`), as
      in the walk detection of Rai et al. (2012): walking repeats itself step after step, the hand
      fiddling with a phone does not.
   c. *No lone steps*: peaks are grouped into bouts, consecutive peaks at most
      ``max_step_interval_s`` apart; bouts of fewer than ``min_bout_steps`` peaks are dropped (a
      phone taken out of a pocket makes one large isolated peak).

   ``PdrParams(step_floor_peak_mps2=1.0, step_floor_prominence_mps2=1.0, min_bout_steps=1)`` is the
   fixed-threshold detector this replaced (peaks above 1.0 m/s^2 of height and prominence), which
   missed most steps slower than about 0.75 m/s. Still missed: the steps of a walker slowing down
   hard for a turn (in the simulator their amplitude falls with the square of the speed), and the
   first few slow steps within a few seconds of a large movement such as a pocket move,
   which raises ``sigma``.
4. **Step length** (:func:`weinberg_step_length`): ``L = K (a_max - a_min)^(1/4)`` with ``a_max``,
   ``a_min`` the extremes of the filtered ``a_up`` over the step (Weinberg 2002).
5. **Heading per step**: the circular mean, over the step, of the direction of the device's y axis
   (the phone's top) projected on the horizontal plane; the phone is assumed held in front of the
   body, top pointing forward.
6. **Manhattan regularisation** (:func:`regularize_headings`, optional): each step heading within
   ``manhattan_threshold_deg`` of one of the walk's dominant axes (estimated from the walk itself,
   modulo 90 degrees) is pulled toward it by ``manhattan_strength`` (1 snaps), a heuristic drift
   elimination in the spirit of Borenstein et al. (2009).
7. **Track** (:func:`steps_to_track`): each step's length is spread evenly over the time since the
   previous step (at most ``max_step_interval_s``, the longest step of a bout, before the step's peak),
   and integrated along the heading of every instant, so that the walk turns where the walker turned
   rather than in a chord from one step to the next; the Manhattan pull of step 6 is applied to
   those instantaneous headings. The walk starts at the origin at the first accelerometer time and
   is sampled at ``track_rate_hz``. ``dense_track=False`` keeps the older integration, one sample
   per step at its peak time (:func:`steps_to_walk`). On simulated rooms the dense track lifts the
   closed-loop plan (doors most); ``docs/benchmarks.md`` has the numbers.

Calibration of ``K`` (``PdrParams.weinberg_k``): fitted on the 13 F1 recordings of the Indoor
Location Competition site-1 sample only (``benchmarks/eval_ilc_odometry.py --fit-k``): for each
recording, the length of the ground-truth waypoint polyline divided by the sum of the Weinberg
factors ``(a_max - a_min)^(1/4)`` of the steps between its first and last waypoint; ``K`` is the
median of those ratios (0.4325). The 11 F2 recordings are held out and reported separately. The
step-detection defaults (2.5 Hz low-pass, 1.0 m/s^2 peak and prominence, 10 degree Manhattan
threshold) were also chosen by the F1 median RMSE only. The adaptive part of the detector keeps
those fixed thresholds as its ceiling, so on the ILC recordings, whose surveyors walk at about
1 m/s with steps of 3-11 m/s^2 prominence, it finds almost the same steps (1341 against 1342 over the
24 files); refitted on F1 with it, ``K`` is again 0.4325, so it was kept. Its floors sit above the sensor noise and most of the
simulated hand fiddling (prominence 90th percentile 0.56 m/s^2) and below the 0.6-1.1 m/s^2 of a
simulated 0.5 m/s step; the relative factors were chosen on the F1 recordings (how many of the
small peaks at their stops and turns on the spot, which lengthen the PDR walk, they admit) and on
simulated slow walks (how many of their steps they keep); ``docs/benchmarks.md`` has the numbers.
Waypoints are never an input of the odometry itself.

References
----------
Weinberg, H. "Using the ADXL202 in Pedometer and Personal Navigation Applications." Analog Devices
application note AN-602, 2002.

Borenstein, J., Ojeda, L., Kwanmuang, S. "Heuristic Reduction of Gyro Drift in IMU-based Personnel
Tracking Systems." Journal of Navigation 62(1), 2009.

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
from scipy import signal
from scipy.ndimage import uniform_filter1d

from w2m_core.errors import InvalidInputError
from w2m_core.types import ImuLog, SensorSeries, Walk

__all__ = [
    "PdrParams",
    "Steps",
    "detect_steps",
    "dominant_axis_rad",
    "fixed_stride_walk",
    "gait_periodicity",
    "pdr_steps",
    "pdr_walk",
    "regularize_headings",
    "running_std",
    "steps_to_track",
    "steps_to_walk",
    "weinberg_step_length",
]

GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True, slots=True)
class PdrParams:
    """Parameters of :func:`pdr_walk`.

    Attributes
    ----------
    lowpass_hz : cut-off of the zero-phase Butterworth low-pass on the vertical acceleration.
    lowpass_order : order of that filter.
    min_step_interval_s : the shortest time between two steps (a cadence cap of 1 / this).
    max_step_interval_s : the longest time between two steps of one walking bout (a cadence floor of
        1 / this); also the longest lag of the periodicity test.
    step_min_peak_mps2 : the height a peak of the filtered vertical acceleration must reach to be a
        step in ordinary walking: the ceiling of the adaptive height threshold.
    step_min_prominence_mps2 : the prominence it must have in ordinary walking: the ceiling of the
        adaptive prominence threshold.
    step_floor_peak_mps2, step_floor_prominence_mps2 : the floors of the adaptive thresholds, m/s^2;
        equal to the ceilings, the thresholds are fixed.
    step_relative_peak, step_relative_prominence : the adaptive thresholds are these multiples of
        the running standard deviation of the filtered vertical acceleration (clipped to floor and
        ceiling).
    step_energy_window_s : the length of the centred window of that running standard deviation.
    step_min_periodicity : a weak peak (under a ceiling) must reach this gait periodicity
        (:func:`gait_periodicity`, in [-1, 1]); -1 turns the test off.
    step_periodicity_window_s : the window of the periodicity test, centred on the peak, seconds.
    min_bout_steps : walking bouts (peaks at most ``max_step_interval_s`` apart) with fewer peaks
        are dropped; 1 keeps lone peaks.
    weinberg_k : ``K`` of the Weinberg model, metres per (m/s^2)^(1/4); calibrated on the ILC F1
        recordings (see the module docstring).
    manhattan : pull step headings toward the walk's dominant axes.
    manhattan_threshold_deg : only headings within this of an axis are pulled.
    manhattan_strength : fraction of the deviation removed, in [0, 1]; 1 snaps to the axis.
    use_rotation_vector : use the Android rotation vector when present; ``False`` forces the
        gyroscope fallback.
    gravity_lowpass_hz : cut-off of the low-pass that estimates gravity in the gyroscope fallback.
    dense_track : integrate each step along the instantaneous heading over the time before it
        (:func:`steps_to_track`); ``False``: one sample per step at its peak (:func:`steps_to_walk`).
    track_rate_hz : sampling rate of the dense track, Hz.
    """

    lowpass_hz: float = 2.5
    lowpass_order: int = 2
    min_step_interval_s: float = 0.3
    max_step_interval_s: float = 1.0
    step_min_peak_mps2: float = 1.0
    step_min_prominence_mps2: float = 1.0
    step_floor_peak_mps2: float = 0.2
    step_floor_prominence_mps2: float = 0.5
    step_relative_peak: float = 1.0
    step_relative_prominence: float = 1.5
    step_energy_window_s: float = 6.0
    step_min_periodicity: float = 0.5
    step_periodicity_window_s: float = 3.0
    min_bout_steps: int = 2
    weinberg_k: float = 0.4325
    manhattan: bool = True
    manhattan_threshold_deg: float = 10.0
    manhattan_strength: float = 1.0
    use_rotation_vector: bool = True
    gravity_lowpass_hz: float = 0.3
    dense_track: bool = True
    track_rate_hz: float = 10.0

    def __post_init__(self) -> None:
        if not self.lowpass_hz > 0 or self.lowpass_order < 1:
            raise InvalidInputError("lowpass_hz must be positive and lowpass_order at least 1")
        if not self.min_step_interval_s > 0:
            raise InvalidInputError(f"min_step_interval_s={self.min_step_interval_s}; it must be positive")
        if not self.max_step_interval_s > self.min_step_interval_s:
            raise InvalidInputError(
                f"max_step_interval_s={self.max_step_interval_s} must exceed "
                f"min_step_interval_s={self.min_step_interval_s}"
            )
        for kind in ("peak", "prominence"):
            floor = getattr(self, f"step_floor_{kind}_mps2")
            ceiling = getattr(self, f"step_min_{kind}_mps2")
            if not 0.0 <= floor <= ceiling:
                raise InvalidInputError(
                    f"step_floor_{kind}_mps2={floor}, step_min_{kind}_mps2={ceiling}; "
                    "the floor must lie in [0, step_min_*]; set both equal for a fixed threshold"
                )
            if not getattr(self, f"step_relative_{kind}") >= 0.0:
                raise InvalidInputError(f"step_relative_{kind} must be non-negative")
        if not (self.step_energy_window_s > 0 and self.step_periodicity_window_s > 0):
            raise InvalidInputError("step_energy_window_s and step_periodicity_window_s must be positive")
        if not -1.0 <= self.step_min_periodicity <= 1.0:
            raise InvalidInputError(
                f"step_min_periodicity={self.step_min_periodicity}; use a value in [-1, 1] (-1: no test)"
            )
        if self.min_bout_steps < 1:
            raise InvalidInputError(
                f"min_bout_steps={self.min_bout_steps}; use 1 or more (1 keeps lone steps)"
            )
        if not self.weinberg_k > 0:
            raise InvalidInputError(f"weinberg_k={self.weinberg_k}; it must be positive")
        if not 0.0 <= self.manhattan_strength <= 1.0:
            raise InvalidInputError(f"manhattan_strength={self.manhattan_strength}; use a value in [0, 1]")
        if not 0.0 <= self.manhattan_threshold_deg <= 45.0:
            raise InvalidInputError(f"manhattan_threshold_deg={self.manhattan_threshold_deg}; use 0..45")
        if not self.track_rate_hz > 0:
            raise InvalidInputError(f"track_rate_hz={self.track_rate_hz}; it must be positive")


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


# --------------------------------------------------------------------------------------------------
# building blocks (pure array functions)


def quat_to_matrix(q_xyzw: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrices of unit quaternions.

    Parameters
    ----------
    q_xyzw : (n, 4) quaternions ``(x, y, z, w)`` (normalised here).

    Returns
    -------
    (n, 3, 3) matrices ``R`` with ``v_world = R @ v_device``.
    """
    q = np.asarray(q_xyzw, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )


def _interp_quat(t_s: NDArray[np.float64], rv: SensorSeries) -> NDArray[np.float64]:
    """Quaternions of ``rv`` at times ``t_s`` (sign-continuous linear interpolation, renormalised)."""
    q = np.array(rv.values, dtype=np.float64)
    flip = np.cumsum(np.r_[0, np.sum(q[1:] * q[:-1], axis=1) < 0]) % 2 == 1
    q[flip] *= -1.0
    out = np.stack([np.interp(t_s, rv.t_s, q[:, k]) for k in range(4)], axis=1)
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True), dtype=np.float64)


def _circular_mean(angle_rad: NDArray[np.float64], weight: NDArray[np.float64] | None = None) -> float:
    w = np.ones_like(angle_rad) if weight is None else weight
    return float(np.arctan2(np.sum(w * np.sin(angle_rad)), np.sum(w * np.cos(angle_rad))))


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

    The three tests of the module docstring (step 3): an amplitude threshold that follows the running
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


# --------------------------------------------------------------------------------------------------
# from a log to steps


def _uniform_grid(acc: SensorSeries) -> tuple[NDArray[np.float64], float]:
    dt = np.diff(acc.t_s)
    dt = dt[dt > 0]
    if dt.size == 0:
        raise InvalidInputError("the accelerometer has fewer than two distinct times; cannot detect steps")
    rate_hz = float(1.0 / np.median(dt))
    n = int(np.floor((acc.t_s[-1] - acc.t_s[0]) * rate_hz)) + 1
    return acc.t_s[0] + np.arange(n) / rate_hz, rate_hz


def _resample(t_s: NDArray[np.float64], series: SensorSeries) -> NDArray[np.float64]:
    return np.stack([np.interp(t_s, series.t_s, series.values[:, k]) for k in range(3)], axis=1)


def _orientation(
    log: ImuLog, t_s: NDArray[np.float64], acc_dev: NDArray[np.float64], rate_hz: float, params: PdrParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(n,) vertical acceleration without gravity and (n,) heading of the device y axis, radians."""
    rv = log.rotation_vector
    if params.use_rotation_vector and rv.n_samples >= 2:
        r = quat_to_matrix(_interp_quat(t_s, rv))
        acc_up = np.einsum("nj,nj->n", r[:, 2, :], acc_dev) - GRAVITY_MPS2
        heading = np.arctan2(r[:, 1, 1], r[:, 0, 1])
        return acc_up, heading
    gyro = log.gyroscope
    if gyro.n_samples < 2:
        raise InvalidInputError(
            f"{log.path}: neither rotation-vector nor gyroscope events; PDR needs one of them for headings"
        )
    g_dev = np.stack(
        [lowpass(acc_dev[:, k], rate_hz, params.gravity_lowpass_hz, 2) for k in range(3)], axis=1
    )
    up = g_dev / np.maximum(np.linalg.norm(g_dev, axis=1, keepdims=True), 1e-9)
    acc_up = np.einsum("nj,nj->n", up, acc_dev) - np.linalg.norm(g_dev, axis=1)
    yaw_rate = np.einsum("nj,nj->n", up, _resample(t_s, gyro))
    heading = np.pi / 2 + np.r_[0.0, np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * np.diff(t_s))]
    return acc_up, heading


def pdr_steps(log: ImuLog, params: PdrParams = PdrParams()) -> Steps:
    """Steps (time, Weinberg length, heading) of a recording, without Manhattan regularisation.

    Parameters
    ----------
    log : the recording; uses the accelerometer and the rotation vector (or the gyroscope).
    params : see :class:`PdrParams`.

    Returns
    -------
    :class:`Steps`.

    Raises
    ------
    InvalidInputError
        Fewer than two accelerometer events, or neither rotation vector nor gyroscope.
    """
    return _steps_and_heading(log, params)[0]


def _steps_and_heading(
    log: ImuLog, params: PdrParams
) -> tuple[Steps, NDArray[np.float64], NDArray[np.float64]]:
    """The steps, and the (n,) uniform time grid (seconds) with the (n,) heading on it (radians)."""
    acc = log.accelerometer
    if acc.n_samples < 2:
        raise InvalidInputError(f"{log.path}: {acc.n_samples} accelerometer event(s); PDR needs a recording")
    t_s, rate_hz = _uniform_grid(acc)
    acc_dev = _resample(t_s, acc)
    acc_up, heading = _orientation(log, t_s, acc_dev, rate_hz, params)
    peaks = detect_steps(acc_up, rate_hz, params)
    t0, t1 = float(acc.t_s[0]), float(acc.t_s[-1])
    if peaks.size == 0:
        z = np.zeros(0)
        return Steps(z, z, z, t0, t1), t_s, heading
    f = lowpass(acc_up, rate_hz, params.lowpass_hz, params.lowpass_order)
    mid = (peaks[1:] + peaks[:-1]) // 2
    half = max(1, round(0.5 * params.min_step_interval_s * rate_hz))
    lo = np.r_[max(0, peaks[0] - 2 * half), mid]  # step windows around each peak
    hi = np.r_[mid, min(f.shape[0], peaks[-1] + 2 * half)]
    a_max = np.maximum.reduceat(f, lo)
    a_min = np.minimum.reduceat(f, lo)
    # reduceat reduces lo[i]..lo[i+1]; the last window must stop at hi[-1]
    a_max[-1], a_min[-1] = f[lo[-1] : hi[-1]].max(), f[lo[-1] : hi[-1]].min()
    length = weinberg_step_length(a_max, a_min, params.weinberg_k)
    # heading of step i: circular mean over the time since the previous step
    h_lo = np.r_[max(0, peaks[0] - 2 * half), peaks[:-1]]
    sin_c = np.r_[0.0, np.cumsum(np.sin(heading))]
    cos_c = np.r_[0.0, np.cumsum(np.cos(heading))]
    h_hi = peaks + 1
    step_heading = np.arctan2(sin_c[h_hi] - sin_c[h_lo], cos_c[h_hi] - cos_c[h_lo])
    return Steps(t_s[peaks], length, step_heading, t0, t1), t_s, heading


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


def pdr_walk(log: ImuLog, params: PdrParams = PdrParams()) -> Walk:
    """Pedestrian dead reckoning: a recording to a walk (Weinberg step length, rotation-vector heading).

    Parameters
    ----------
    log : the recording (waypoints are not used).
    params : see :class:`PdrParams`; ``manhattan=False`` keeps the raw headings.

    Returns
    -------
    :class:`~w2m_core.types.Walk` with ``t_s`` on the recording's clock (Unix seconds) and ``xy_m`` in
    metres, x east and y north with the rotation vector (an arbitrary rotation with the gyroscope
    fallback), starting at the origin.
    """
    steps, t_s, heading = _steps_and_heading(log, params)
    if not params.dense_track:
        step_heading = steps.heading_rad
        if params.manhattan and steps.n_steps:
            step_heading = regularize_headings(
                step_heading,
                threshold_deg=params.manhattan_threshold_deg,
                strength=params.manhattan_strength,
                weight=steps.length_m,
            )
        return steps_to_walk(steps, step_heading)
    if params.manhattan and steps.n_steps:
        # the axes come from the steps (their length-weighted headings), as without the dense track
        axis = dominant_axis_rad(steps.heading_rad, steps.length_m)
        heading = regularize_headings(
            heading, axis, threshold_deg=params.manhattan_threshold_deg, strength=params.manhattan_strength
        )
    return _track(steps, t_s, heading, params)


def _track(steps: Steps, t_s: NDArray[np.float64], heading: NDArray[np.float64], params: PdrParams) -> Walk:
    if t_s.shape[0] < 2:
        return steps_to_walk(steps)
    return steps_to_track(steps, t_s, heading, params.max_step_interval_s, params.track_rate_hz)


def fixed_stride_walk(log: ImuLog, stride_m: float = 0.7, params: PdrParams = PdrParams()) -> Walk:
    """The fixed-stride baseline: the same steps and raw headings, every step ``stride_m`` long.

    Parameters
    ----------
    log : the recording.
    stride_m : the length of every step, metres.
    params : step detection and orientation parameters (Manhattan regularisation is not applied).

    Returns
    -------
    :class:`~w2m_core.types.Walk`, as :func:`pdr_walk`.
    """
    if not stride_m > 0:
        raise InvalidInputError(f"stride_m={stride_m}; it must be positive")
    steps, t_s, heading = _steps_and_heading(log, params)
    fixed = Steps(
        steps.t_s, np.full(steps.n_steps, float(stride_m)), steps.heading_rad, steps.t_start_s, steps.t_end_s
    )
    if not params.dense_track:
        return steps_to_walk(fixed)
    return _track(fixed, t_s, heading, params)
