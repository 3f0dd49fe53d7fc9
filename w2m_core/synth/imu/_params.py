"""Parameters of the IMU simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass

from w2m_core.params import POSITIVE, UNIT, Interval, check_fields, check_range

__all__ = ["ImuSimParams"]


@dataclass(frozen=True, slots=True)
class ImuSimParams:
    """Parameters of :func:`simulate_imu` (see :mod:`w2m_core.synth.imu` for the model).

    Ranges ``(low, high)`` are drawn uniformly once per walk.

    Attributes
    ----------
    rate_hz : sampling rate of the four sensors, hertz, in [20, 200].
    start_unix_s : Unix time of the first event, seconds (rounded to the millisecond).
    still_start_range_s, still_end_range_s : standing still before and after walking, seconds (>= 0).
    cadence_at_1mps_hz : step frequency at 1 m/s, hertz.
    cadence_speed_exponent : ``e`` in ``f = f1 v^e``, in [0, 1].
    step_frequency_range_hz : the cadence is clipped to this range, hertz.
    walker_cadence_scale_range : per-walker factor on ``cadence_at_1mps_hz``.
    cadence_jitter_frac : relative standard deviation of the slow cadence variation.
    weinberg_k : the walker's Weinberg constant ``k``, metres per (m/s^2)^(1/4): a step of length
        ``L`` has a vertical acceleration of ``(L / k)^4`` m/s^2 peak to peak (fundamental).
    walker_amplitude_scale_range : per-walker factor ``s`` on that amplitude.
    step_amplitude_jitter_frac : relative standard deviation of the per-step amplitude.
    heel_strike_harmonic_ratio : amplitude of the second harmonic relative to the fundamental.
    forward_accel_ratio : forward acceleration amplitude relative to the vertical one.
    lateral_sway_ratio : lateral acceleration amplitude (at half the cadence) relative to the vertical one.
    yaw_sway_amplitude_rad : yaw sway of the phone at half the cadence, radians (at a 0.6 m step).
    pitch_bob_amplitude_rad : pitch bob at the cadence, radians (at a 0.6 m step).
    body_smoothing_s : standard deviation of the Gaussian smoothing of the walk's velocity, seconds.
    pitch_range_rad : pitch of the phone (top raised above horizontal), radians, in (-pi/2, pi/2).
    roll_range_rad : roll of the phone, radians, in (-pi/2, pi/2).
    heading_offset_range_rad : yaw of the phone's top relative to the walking direction, radians.
    tilt_variation_std_rad : standard deviation of the slow variation of pitch and roll, radians.
    heading_offset_variation_std_rad : standard deviation of the slow variation of the offset, radians.
    pose_corr_time_s : correlation time of those slow variations, seconds.
    walk_frame_rotation_range_rad : angle ``rho`` of the walk frame's x axis, counter-clockwise from
        east, radians.
    fiddle_angle_std_rad : standard deviation of the hand's rotations while standing still, radians.
    fiddle_accel_std_mps2 : standard deviation of the hand's accelerations while standing still, m/s^2.
    pocket_prob : probability, at each end, that the phone comes out of (goes into) a pocket.
    pocket_transfer_s : duration of that move, seconds.
    pocket_lift_m : height the phone is lifted from the pocket to the hand, metres.
    accel_noise_std_mps2 : white noise of the accelerometer, m/s^2.
    accel_bias_std_mps2 : per-axis constant accelerometer bias, standard deviation, m/s^2.
    gyro_noise_std_radps : white noise of the gyroscope, rad/s.
    gyro_bias_std_radps : per-axis constant gyroscope bias, standard deviation, rad/s.
    mag_field_ut : strength of the Earth's magnetic field, microtesla.
    mag_inclination_rad : its inclination below the horizontal (northern hemisphere > 0), radians.
    mag_noise_std_ut : white noise of the magnetometer, microtesla.
    mag_disturbance_std_ut : per-axis indoor disturbance (slowly varying), standard deviation, microtesla.
    mag_disturbance_corr_s : correlation time of the disturbance, seconds.
    rv_heading_rw_rad_per_sqrt_s : heading random walk of the rotation vector, rad per sqrt(second).
    rv_heading_noise_std_rad : white heading noise of the rotation vector, radians.
    rv_tilt_error_std_rad : slowly varying tilt error of the rotation vector, radians.
    waypoint_interval_range_s : time between ground-truth waypoints, seconds (> 0).
    """

    rate_hz: float = 50.0
    start_unix_s: float = 1.6e9
    still_start_range_s: tuple[float, float] = (2.0, 4.0)
    still_end_range_s: tuple[float, float] = (2.0, 4.0)
    cadence_at_1mps_hz: float = 1.75
    cadence_speed_exponent: float = 0.5
    step_frequency_range_hz: tuple[float, float] = (1.2, 2.4)
    walker_cadence_scale_range: tuple[float, float] = (0.95, 1.05)
    cadence_jitter_frac: float = 0.03
    weinberg_k: float = 0.41
    walker_amplitude_scale_range: tuple[float, float] = (0.85, 1.15)
    step_amplitude_jitter_frac: float = 0.1
    heel_strike_harmonic_ratio: float = 0.3
    forward_accel_ratio: float = 0.4
    lateral_sway_ratio: float = 0.25
    yaw_sway_amplitude_rad: float = 0.03
    pitch_bob_amplitude_rad: float = 0.01
    body_smoothing_s: float = 0.15
    pitch_range_rad: tuple[float, float] = (0.1, 0.6)
    roll_range_rad: tuple[float, float] = (-0.15, 0.15)
    heading_offset_range_rad: tuple[float, float] = (-0.1, 0.1)
    tilt_variation_std_rad: float = 0.04
    heading_offset_variation_std_rad: float = 0.02
    pose_corr_time_s: float = 3.0
    walk_frame_rotation_range_rad: tuple[float, float] = (-math.pi, math.pi)
    fiddle_angle_std_rad: float = 0.03
    fiddle_accel_std_mps2: float = 0.15
    pocket_prob: float = 0.0
    pocket_transfer_s: float = 1.2
    pocket_lift_m: float = 0.4
    accel_noise_std_mps2: float = 0.03
    accel_bias_std_mps2: float = 0.05
    gyro_noise_std_radps: float = 0.005
    gyro_bias_std_radps: float = 0.003
    mag_field_ut: float = 50.0
    mag_inclination_rad: float = 1.0
    mag_noise_std_ut: float = 0.4
    mag_disturbance_std_ut: float = 4.0
    mag_disturbance_corr_s: float = 3.0
    rv_heading_rw_rad_per_sqrt_s: float = 0.003
    rv_heading_noise_std_rad: float = 0.005
    rv_tilt_error_std_rad: float = 0.01
    waypoint_interval_range_s: tuple[float, float] = (4.0, 6.0)

    def __post_init__(self) -> None:
        half_pi = math.pi / 2
        check_range("still_start_range_s", self.still_start_range_s, lo=0.0, hi=3600.0)
        check_range("still_end_range_s", self.still_end_range_s, lo=0.0, hi=3600.0)
        check_range("step_frequency_range_hz", self.step_frequency_range_hz, lo=0.3, hi=4.0)
        check_range("walker_cadence_scale_range", self.walker_cadence_scale_range, lo=0.5, hi=2.0)
        check_range("walker_amplitude_scale_range", self.walker_amplitude_scale_range, lo=0.1, hi=10.0)
        check_range("pitch_range_rad", self.pitch_range_rad, lo=-half_pi + 0.1, hi=half_pi - 0.1)
        check_range("roll_range_rad", self.roll_range_rad, lo=-half_pi + 0.1, hi=half_pi - 0.1)
        check_range("heading_offset_range_rad", self.heading_offset_range_rad, lo=-half_pi, hi=half_pi)
        check_range("walk_frame_rotation_range_rad", self.walk_frame_rotation_range_rad)
        check_range("waypoint_interval_range_s", self.waypoint_interval_range_s, lo=0.05)
        check_fields(
            self,
            {
                "rate_hz": Interval(20.0, 200.0),
                "start_unix_s": Interval(0.0, 1e11, hi_open=True),
                "cadence_at_1mps_hz": Interval(0.5, 3.0),
                "cadence_speed_exponent": UNIT,
                "cadence_jitter_frac": Interval(0.0, 0.3),
                "weinberg_k": Interval(0.05, 2.0),
                "step_amplitude_jitter_frac": Interval(0.0, 0.5),
                "heel_strike_harmonic_ratio": UNIT,
                "forward_accel_ratio": Interval(0.0, 2.0),
                "lateral_sway_ratio": Interval(0.0, 2.0),
                "yaw_sway_amplitude_rad": Interval(0.0, 0.5),
                "pitch_bob_amplitude_rad": Interval(0.0, 0.5),
                "body_smoothing_s": Interval(0.0, 2.0),
                "tilt_variation_std_rad": Interval(0.0, 0.3),
                "heading_offset_variation_std_rad": Interval(0.0, 0.3),
                "pose_corr_time_s": POSITIVE,
                "fiddle_angle_std_rad": Interval(0.0, 0.5),
                "fiddle_accel_std_mps2": Interval(0.0, 5.0),
                "pocket_prob": UNIT,
                "pocket_transfer_s": Interval(0.2, 10.0),
                "pocket_lift_m": Interval(0.0, 2.0),
                "accel_noise_std_mps2": Interval(0.0, 5.0),
                "accel_bias_std_mps2": Interval(0.0, 2.0),
                "gyro_noise_std_radps": Interval(0.0, 1.0),
                "gyro_bias_std_radps": Interval(0.0, 0.5),
                "mag_field_ut": Interval(0.0, 200.0, lo_open=True),
                "mag_inclination_rad": Interval(-half_pi, half_pi),
                "mag_noise_std_ut": Interval(0.0, 50.0),
                "mag_disturbance_std_ut": Interval(0.0, 100.0),
                "mag_disturbance_corr_s": POSITIVE,
                "rv_heading_rw_rad_per_sqrt_s": Interval(0.0, 0.5),
                "rv_heading_noise_std_rad": Interval(0.0, 0.5),
                "rv_tilt_error_std_rad": Interval(0.0, 0.3),
            },
            finite=True,
        )
