"""Parameters of pedestrian dead reckoning (:func:`w2m_core.odometry.pdr_walk`): one frozen dataclass.

Every field has its unit in its name or its docstring; :class:`PdrParams` checks ranges on creation
and raises :class:`~w2m_core.errors.InvalidInputError` naming the field and the range to use.
"""

from __future__ import annotations

from dataclasses import dataclass

from w2m_core.errors import InvalidInputError
from w2m_core.params import POSITIVE, UNIT, Interval, check_fields

__all__ = ["PdrParams"]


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
        recordings (measured: docs/benchmarks.md).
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
        check_fields(self, {"min_step_interval_s": POSITIVE})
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
        check_fields(self, dict.fromkeys(("step_energy_window_s", "step_periodicity_window_s"), POSITIVE))
        if not -1.0 <= self.step_min_periodicity <= 1.0:
            raise InvalidInputError(
                f"step_min_periodicity={self.step_min_periodicity}; use a value in [-1, 1] (-1: no test)"
            )
        if self.min_bout_steps < 1:
            raise InvalidInputError(
                f"min_bout_steps={self.min_bout_steps}; use 1 or more (1 keeps lone steps)"
            )
        check_fields(
            self,
            {
                "weinberg_k": POSITIVE,
                "manhattan_strength": UNIT,
                "manhattan_threshold_deg": Interval(0.0, 45.0),
                "track_rate_hz": POSITIVE,
            },
        )
