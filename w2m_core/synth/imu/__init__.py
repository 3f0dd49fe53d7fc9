"""Simulated phone IMU recordings of a walk, and a writer of Android sensor logs.

:func:`simulate_imu` turns a :class:`~w2m_core.types.Walk` into the :class:`~w2m_core.types.ImuLog`
a phone held in front of the walker would have recorded; :func:`write_android_log` writes any
:class:`~w2m_core.types.ImuLog` in the Indoor Location Competition text layout that
:func:`~w2m_core.recordings.read_android_log` reads. Together with :func:`w2m_core.odometry.pdr_walk`
they close the loop *walk -> IMU log -> pedestrian dead reckoning -> walk*; :func:`rigid_align_to_truth`
scores the result.

The model
---------
*Frames.* The walk frame (metres) is turned by an angle ``rho`` (``walk_frame_rotation_range_rad``) into
the Android world frame (x east, y north, z up). The device frame is the phone's (x right, y top, z out
of the screen). Times ``tau`` count seconds from the start of walking; the log stands still for
``T0`` seconds before (``still_start_range_s``) and ``T1`` seconds after (``still_end_range_s``).

*Body.* The walk's velocity is smoothed with a Gaussian of ``body_smoothing_s``; its norm is the speed
``v(tau)``, its direction the walking heading ``theta(tau)`` (held while ``v < 0.2`` m/s, so that the
sway of a pause does not turn the body), its derivative the horizontal acceleration.

*Steps.* The cadence ``f = clip(f1 v^e, step_frequency_range_hz)`` with ``f1 = cadence_at_1mps_hz``
times a per-walker factor and ``e = cadence_speed_exponent`` (``f ~ sqrt(v)``: 1.2 Hz at 0.5 m/s,
1.75 Hz at 1 m/s, 2.1 Hz at 1.4 m/s, as in gait studies), so a step is ``L = v / f`` long. The step
phase ``phi = 2 pi int f dt``. The vertical acceleration is

``a_up = (A / 2) (cos phi + h cos 2 phi)``,   ``A = s (1 + j_k) (L / k)^4``

(``h = heel_strike_harmonic_ratio``, ``k = weinberg_k``, ``s`` a per-walker factor, ``j_k`` a per-step
jitter): Weinberg's law read backwards, so that the Weinberg estimate of PDR recovers ``L``. The default
``k = 0.41`` is tuned so that :func:`~w2m_core.odometry.pdr_walk` with its defaults measures the
straight walks of a steady walker about right (the tuning: ``docs/benchmarks.md``, design history). Forward and
lateral accelerations follow the steps (``forward_accel_ratio``, ``lateral_sway_ratio``; lateral at
half the cadence).

*Device pose.* Yaw ``theta + rho - pi/2 + offset`` (the phone's top points along the walk; ``offset``
from ``heading_offset_range_rad`` plus a slow variation), pitch and roll drawn per walk and varying
slowly (``tilt_variation_std_rad``, correlation ``pose_corr_time_s``), plus a yaw sway at half the
cadence and a pitch bob at the cadence, both growing with the step length. While standing still the hand
"fiddles" (small random rotations and accelerations, ``fiddle_*``) and, with probability
``pocket_prob`` at each end, the phone is taken out of (put into) a pocket: a minimum-jerk rotation from
(to) a vertical pose and a lift of ``pocket_lift_m`` over ``pocket_transfer_s``.

*Sensors* (all at ``rate_hz``, on whole milliseconds, the same times for the four sensors as in the
ILC logs): accelerometer ``R^T (a + g e_z) + b_a + n_a``, gyroscope ``omega + b_g + n_g`` with ``omega``
the body rate of the pose ``R`` (finite differences of consecutive poses), magnetometer ``R^T B +
n_m`` with ``B`` the Earth field (``mag_field_ut``, ``mag_inclination_rad``) plus a slowly varying
indoor disturbance, rotation vector ``Rz(psi) E R`` with ``psi`` a heading random walk plus white noise
and ``E`` a small slowly varying tilt error. Values are rounded to the decimals
:func:`write_android_log` writes (7; 9 for the rotation vector), so a write/read round trip is exact to
the last bit or two. ``TYPE_WAYPOINT`` ground truth: the walk's positions (walk frame, not rotated by
``rho``) at the start of walking, every ``waypoint_interval_range_s`` and at the end of walking, so
``log.waypoints.t_s[0]`` is the Unix time of the walk's first sample.

References
----------
Weinberg, H. "Using the ADXL202 in Pedometer and Personal Navigation Applications." Analog Devices
application note AN-602, 2002.

Grieve, D. W., Gear, R. J. "The relationships between length of stride, step frequency, time of swing
and speed of walking for children and adults." Ergonomics 9(5), 1966.

Flash, T., Hogan, N. "The coordination of arm movements: an experimentally confirmed mathematical
model." Journal of Neuroscience 5(7), 1985 (the minimum-jerk profile of the pocket moves).
"""

from w2m_core.synth.imu._align import rigid_align_to_truth
from w2m_core.synth.imu._constants import GRAVITY_MPS2, SIMULATED_PATH
from w2m_core.synth.imu._params import ImuSimParams
from w2m_core.synth.imu._simulate import simulate_imu
from w2m_core.synth.imu._writer import write_android_log

__all__ = [
    "GRAVITY_MPS2",
    "SIMULATED_PATH",
    "ImuSimParams",
    "rigid_align_to_truth",
    "simulate_imu",
    "write_android_log",
]
