"""Parameters of the walk simulation and of the odometry-error model."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal, cast, get_args

import numpy as np

from w2m_core.errors import InvalidInputError
from w2m_core.params import NON_NEGATIVE, POSITIVE, UNIT, Interval, check_fields, check_range

__all__ = ["BEHAVIOURS", "Behaviour", "OdometryErrorParams", "WalkSimParams"]

Behaviour = Literal["tour", "visits", "wander"]
BEHAVIOURS: tuple[Behaviour, ...] = cast(tuple[Behaviour, ...], get_args(Behaviour))


class _FrozenProbs(Mapping[str, float]):
    """A read-only, hashable mapping (so that parameter objects stay hashable)."""

    __slots__ = ("_d",)

    def __init__(self, d: Mapping[str, float]) -> None:
        self._d = {str(k): float(v) for k, v in d.items()}

    def __getitem__(self, key: str) -> float:
        return self._d[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._d.items())))

    def __repr__(self) -> str:
        return repr(self._d)


def _default_behaviour_probs() -> Mapping[str, float]:
    return _FrozenProbs({"tour": 0.6, "visits": 0.25, "wander": 0.15})


@dataclass(frozen=True, slots=True)
class WalkSimParams:
    """Parameters of the walk simulation (paper Sec. 6 and the extra behaviours).

    Attributes
    ----------
    speed_range_mps : walking speed, drawn once per walk, metres per second.
    speed_variation_frac : relative amplitude of the slow speed variation along the walk (the
        speed stays inside ``speed_range_mps``).
    speed_wavelength_range_m : wavelengths of the slow speed variation, metres of path.
    rate_range_hz : sampling rate, drawn once per walk, hertz.
    block_size_m : side of the blocks of the stratified sampling ("tour"), metres.
    wall_buffer_cells : cells by which the free space is shrunk along walls and furniture for
        sampling and routing.
    outside_shrunk_cost : cost factor of grid edges outside the shrunk free space; a large value
        keeps paths in the shrunk space unless it disconnects their ends.
    los_clearance_m : clearance kept from occupied cells by string pulling (box half-width), metres.
    smoothing_cut_m : largest corner cut of the first Chaikin pass, metres (halved at each pass).
    smoothing_passes : number of Chaikin passes.
    loop_margin_range_m : distance of the four loop points outside a furniture bounding box, metres.
    end_at_door_prob : probability that a walk ends at a door (when the room has doors).
    pause_prob_per_s : rate of pauses, per second of walking.
    pause_range_s : duration of a pause, seconds.
    sway_amplitude_m : amplitude of the sway while standing still, metres.
    min_speed_factor : the lowest fraction of the walking speed kept when slowing down for turns,
        pauses and at the start and end.
    ramp_m : path length over which the walker speeds up and slows down at starts, stops and
        pauses, metres.
    turn_window_m : half-width of the path window over which the heading change is measured for
        slowing down at turns, metres.
    visits_n_furniture_max : most furniture items visited ("visits").
    visits_n_poi_range : how many extra points of interest are visited ("visits").
    visits_return_prob : probability of going back to the entrance between two visits.
    wander_coverage_range : fraction of the room's 1 m blocks a wander covers.
    wander_clearance_range_m : clearance a wander keeps from obstacles, metres (at most one cell).
    wander_turn_rad_per_sqrt_m : heading random-walk intensity of a wander, rad per sqrt(metre).
    wander_goal_pull_per_m : how fast the wander heading turns toward its current goal, per metre.
    wander_max_length_m : longest wander, metres.
    behaviour_probs : probability of each behaviour when :func:`simulate_walk` draws one; normalised.
        Stored as a read-only, hashable mapping.
    """

    speed_range_mps: tuple[float, float] = (0.7, 1.4)
    speed_variation_frac: float = 0.1
    speed_wavelength_range_m: tuple[float, float] = (4.0, 20.0)
    rate_range_hz: tuple[float, float] = (10.0, 50.0)
    block_size_m: float = 2.0
    wall_buffer_cells: int = 1
    outside_shrunk_cost: float = 10.0
    los_clearance_m: float = 0.1
    smoothing_cut_m: float = 0.3
    smoothing_passes: int = 3
    loop_margin_range_m: tuple[float, float] = (0.3, 0.8)
    end_at_door_prob: float = 0.7
    pause_prob_per_s: float = 0.03
    pause_range_s: tuple[float, float] = (0.5, 3.0)
    sway_amplitude_m: float = 0.02
    min_speed_factor: float = 0.4
    ramp_m: float = 0.5
    turn_window_m: float = 0.4
    visits_n_furniture_max: int = 4
    visits_n_poi_range: tuple[int, int] = (1, 3)
    visits_return_prob: float = 0.3
    wander_coverage_range: tuple[float, float] = (0.3, 0.7)
    wander_clearance_range_m: tuple[float, float] = (0.15, 0.25)
    wander_turn_rad_per_sqrt_m: float = 0.6
    wander_goal_pull_per_m: float = 1.0
    wander_max_length_m: float = 150.0
    behaviour_probs: Mapping[str, float] = field(default_factory=_default_behaviour_probs)

    def __post_init__(self) -> None:
        check_range("speed_range_mps", self.speed_range_mps, lo=0.0, strict_lo=True)
        check_range("speed_wavelength_range_m", self.speed_wavelength_range_m, lo=0.0, strict_lo=True)
        check_range("rate_range_hz", self.rate_range_hz, lo=0.0, strict_lo=True)
        check_range("loop_margin_range_m", self.loop_margin_range_m, lo=0.0)
        check_range("pause_range_s", self.pause_range_s, lo=0.0, strict_lo=True)
        check_range("visits_n_poi_range", self.visits_n_poi_range, lo=0.0)
        check_range("wander_coverage_range", self.wander_coverage_range, lo=0.0, hi=1.0)
        check_range("wander_clearance_range_m", self.wander_clearance_range_m, lo=0.0, strict_lo=True)
        check_fields(
            self,
            {
                "speed_variation_frac": Interval(0.0, 1.0, hi_open=True),
                "block_size_m": POSITIVE,
                "wall_buffer_cells": NON_NEGATIVE,
                "outside_shrunk_cost": Interval(1.0),
                "los_clearance_m": NON_NEGATIVE,
                "smoothing_cut_m": NON_NEGATIVE,
                "smoothing_passes": NON_NEGATIVE,
                "end_at_door_prob": UNIT,
                "pause_prob_per_s": NON_NEGATIVE,
                "sway_amplitude_m": NON_NEGATIVE,
                "min_speed_factor": Interval(0.0, 1.0, lo_open=True),
                "ramp_m": NON_NEGATIVE,
                "turn_window_m": POSITIVE,
                "visits_n_furniture_max": NON_NEGATIVE,
                "visits_return_prob": UNIT,
                "wander_turn_rad_per_sqrt_m": NON_NEGATIVE,
                "wander_goal_pull_per_m": Interval(0.0, 5.0),
                "wander_max_length_m": POSITIVE,
            },
            finite=True,
        )
        probs = dict(self.behaviour_probs)
        unknown = set(probs) - set(BEHAVIOURS)
        if unknown:
            raise InvalidInputError(
                f"behaviour_probs names unknown behaviours {sorted(unknown)}; use {list(BEHAVIOURS)}"
            )
        vals = np.array(list(probs.values()), dtype=np.float64)
        if vals.size == 0 or not np.all(np.isfinite(vals)) or np.any(vals < 0) or vals.sum() <= 0:
            raise InvalidInputError(f"behaviour_probs={probs}; give non-negative weights with a positive sum")
        object.__setattr__(self, "behaviour_probs", _FrozenProbs(probs))


@dataclass(frozen=True, slots=True)
class OdometryErrorParams:
    """Errors of inertial odometry, for "measured-like" walks.

    The heading error ``psi(t) = b t + sigma W(t)`` (``W`` a standard Wiener process, ``t`` from the
    first sample) rotates every displacement; a scale error ``1 + e`` stretches it; a correlated
    position noise is added on top. The walker stands still, holding the phone, before and after.

    Attributes
    ----------
    heading_bias_range_rad_per_s : the yaw-rate bias ``b`` is drawn uniformly in this range, rad/s.
    heading_rw_rad_per_sqrt_s : ``sigma``, heading random-walk intensity, rad per sqrt(second).
    scale_error_range : the scale error ``e`` is drawn uniformly in this range (0.05 = 5 % too long).
    noise_std_m : standard deviation of the position noise, metres.
    noise_corr_time_s : correlation time of the position noise, seconds (0: white noise).
    still_start_range_s : duration of standing still before the walk, seconds.
    still_end_range_s : duration of standing still after the walk, seconds.
    jitter_std_m : standard deviation of the hand jitter while standing still, metres.
    """

    heading_bias_range_rad_per_s: tuple[float, float] = (-0.003, 0.003)
    heading_rw_rad_per_sqrt_s: float = 0.003
    scale_error_range: tuple[float, float] = (-0.05, 0.05)
    noise_std_m: float = 0.02
    noise_corr_time_s: float = 0.5
    still_start_range_s: tuple[float, float] = (1.0, 4.0)
    still_end_range_s: tuple[float, float] = (1.0, 4.0)
    jitter_std_m: float = 0.01

    def __post_init__(self) -> None:
        check_range("heading_bias_range_rad_per_s", self.heading_bias_range_rad_per_s)
        check_range("scale_error_range", self.scale_error_range, lo=-1.0, strict_lo=True)
        check_range("still_start_range_s", self.still_start_range_s, lo=0.0)
        check_range("still_end_range_s", self.still_end_range_s, lo=0.0)
        scales = ("heading_rw_rad_per_sqrt_s", "noise_std_m", "noise_corr_time_s", "jitter_std_m")
        check_fields(self, dict.fromkeys(scales, NON_NEGATIVE), finite=True)
