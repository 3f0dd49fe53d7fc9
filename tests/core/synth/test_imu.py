"""Phone-IMU simulation: known answers, the Android-log round trip, and the closed loop through PDR."""

from __future__ import annotations

import gzip
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tests.common import IMU_SERIES
from w2m_core.errors import InvalidInputError
from w2m_core.odometry import PdrParams, pdr_steps, pdr_walk
from w2m_core.recordings import ImuLog, SensorSeries, read_android_log
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.synth.imu import (
    GRAVITY_MPS2,
    SIMULATED_PATH,
    ImuSimParams,
    rigid_align_to_truth,
    simulate_imu,
    write_android_log,
)
from w2m_core.synth.walks import WalkSimParams
from w2m_core.types import Walk

ILC = Path(__file__).resolve().parents[4] / "shared" / "data" / "ilc-site1"

# a walker without per-walker or per-step variation: cadence exactly 1.75 sqrt(v) Hz
STEADY = ImuSimParams(
    walker_cadence_scale_range=(1.0, 1.0),
    walker_amplitude_scale_range=(1.0, 1.0),
    cadence_jitter_frac=0.0,
    step_amplitude_jitter_frac=0.0,
)
# no noise, no bias, no fiddling: a still phone measures exactly gravity
QUIET = ImuSimParams(
    accel_noise_std_mps2=0.0,
    accel_bias_std_mps2=0.0,
    gyro_noise_std_radps=0.0,
    gyro_bias_std_radps=0.0,
    fiddle_angle_std_rad=0.0,
    fiddle_accel_std_mps2=0.0,
    tilt_variation_std_rad=0.0,
    heading_offset_variation_std_rad=0.0,
)


def straight_walk(length_m: float = 20.0, speed_mps: float = 1.2, rate_hz: float = 20.0) -> Walk:
    """A straight walk along +x at constant speed, from the origin."""
    t = np.arange(0.0, length_m / speed_mps + 1e-9, 1.0 / rate_hz)
    return Walk(t, np.c_[t * speed_mps, np.zeros_like(t)])


def time_offset_s(log: ImuLog, walk: Walk) -> float:
    """The log's clock minus the walk's (the first waypoint is the walk's first sample)."""
    return float(log.waypoints.t_s[0] - walk.t_s[0])


# ---- the straight walk -----------------------------------------------------------------------------


@pytest.mark.parametrize("rate_hz", [20.0, 50.0, 200.0])
@pytest.mark.parametrize("speed_mps", [0.9, 1.2, 1.4])
def test_straight_walk_steps_match_cadence(rate_hz: float, speed_mps: float) -> None:
    walk = straight_walk(speed_mps=speed_mps)
    log = simulate_imu(walk, np.random.default_rng(0), replace(STEADY, rate_hz=rate_hz))
    expected = 1.75 * math.sqrt(speed_mps) * walk.duration_s  # cadence * duration
    steps = pdr_steps(log)
    assert abs(steps.n_steps - expected) <= 1.5
    assert pdr_walk(log).length_m == pytest.approx(walk.length_m, rel=0.1)
    assert log.accelerometer.rate_hz == pytest.approx(rate_hz, rel=0.02)


def test_straight_walk_frames() -> None:
    """Walk frame x turned by rho from east: PDR (x east, y north) walks toward rho."""
    walk = straight_walk()
    for rho in (0.0, math.pi / 2, -2.0):
        p = replace(STEADY, walk_frame_rotation_range_rad=(rho, rho), heading_offset_range_rad=(0.0, 0.0))
        est = pdr_walk(simulate_imu(walk, np.random.default_rng(1), p))
        end = est.xy_m[-1]
        assert math.atan2(end[1], end[0]) == pytest.approx(rho, abs=0.05)
        assert float(np.hypot(*end)) == pytest.approx(20.0, rel=0.1)


def test_gyroscope_integrates_to_the_turn() -> None:
    """An L: 10 m east then 10 m north; the gyroscope alone (PDR's fallback) turns by +90 degrees."""
    a = np.c_[np.linspace(0.0, 10.0, 101), np.zeros(101)]
    b = np.c_[np.full(100, 10.0), np.linspace(0.1, 10.0, 100)]
    xy = np.vstack([a, b])
    walk = Walk(np.arange(len(xy)) * 0.1, xy)  # 1 m/s
    params = PdrParams(use_rotation_vector=False, manhattan=False)
    quiet = replace(QUIET, walker_cadence_scale_range=(1.0, 1.0))  # no gyroscope noise or bias
    for seed in range(3):
        for sim, tol_rad in ((quiet, 0.05), (ImuSimParams(), 0.15)):  # bias 0.003 rad/s over 20 s
            steps = pdr_steps(simulate_imu(walk, np.random.default_rng(seed), sim), params)
            turn = np.unwrap(steps.heading_rad)
            assert float(np.median(turn[-5:]) - np.median(turn[:5])) == pytest.approx(
                math.pi / 2, abs=tol_rad
            )


def test_standing_still_measures_gravity() -> None:
    walk = straight_walk()
    p = replace(QUIET, still_start_range_s=(3.0, 3.0), still_end_range_s=(3.0, 3.0))
    log = simulate_imu(walk, np.random.default_rng(2), p)
    acc = log.accelerometer
    before = acc.t_s < log.waypoints.t_s[0] - 1.0  # the walk's smoothed start is 1 s away
    after = acc.t_s > log.waypoints.t_s[-1] + 1.0
    assert before.sum() == pytest.approx(2.0 * 50, abs=2) and after.sum() > 90
    norm = np.linalg.norm(acc.values, axis=1)
    np.testing.assert_allclose(norm[before | after], GRAVITY_MPS2, atol=1e-6)
    np.testing.assert_allclose(log.gyroscope.values[before], 0.0, atol=1e-6)
    # with the default noise, bias and fiddling: still about 9.81 on average
    noisy = simulate_imu(walk, np.random.default_rng(2), ImuSimParams(still_start_range_s=(3.0, 3.0)))
    still = noisy.accelerometer.t_s < noisy.waypoints.t_s[0] - 0.5
    assert float(np.linalg.norm(noisy.accelerometer.values[still], axis=1).mean()) == pytest.approx(
        9.81, abs=0.15
    )


def test_log_layout() -> None:
    walk = straight_walk()
    p = ImuSimParams(
        rate_hz=30.0, start_unix_s=1.7e9, still_start_range_s=(2.0, 2.0), still_end_range_s=(1.0, 1.0)
    )
    log = simulate_imu(walk, np.random.default_rng(3), p)
    n = math.floor((3.0 + walk.duration_s) * 30.0 + 1e-9) + 1
    for s in (log.accelerometer, log.gyroscope, log.magnetometer, log.rotation_vector):
        assert s.n_samples == n
        np.testing.assert_array_equal(s.t_s, log.accelerometer.t_s)
    t_ms = log.accelerometer.t_s * 1000.0
    np.testing.assert_allclose(t_ms, np.round(t_ms), atol=1e-3)  # whole milliseconds
    assert log.accelerometer.t_s[0] == 1.7e9
    q = log.rotation_vector.values
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.all(q[:, 3] >= 0)
    # waypoints: the walk's positions, at its start, about every 5 s, and at its end
    wp = log.waypoints
    assert wp.t_s[0] == pytest.approx(1.7e9 + 2.0)
    assert wp.t_s[-1] == pytest.approx(wp.t_s[0] + walk.duration_s, abs=1e-3)
    assert np.all(np.diff(wp.t_s) > 1.0)
    np.testing.assert_allclose(wp.xy_m[:, 0], (wp.t_s - wp.t_s[0]) * 1.2, atol=1e-5)
    assert 4 <= wp.n_points <= 5  # 16.7 s: 0, ~5, ~10, (~15), end
    assert log.path == SIMULATED_PATH
    assert dict(log.report.rows_by_type) == {
        "TYPE_ACCELEROMETER": n,
        "TYPE_MAGNETIC_FIELD": n,
        "TYPE_GYROSCOPE": n,
        "TYPE_ROTATION_VECTOR": n,
        "TYPE_WAYPOINT": wp.n_points,
    }
    mag = np.linalg.norm(log.magnetometer.values, axis=1)
    assert 35.0 < float(np.median(mag)) < 65.0  # microtesla, as in the ILC logs


def test_same_seed_same_log() -> None:
    walk = straight_walk(length_m=5.0)
    a = simulate_imu(walk, np.random.default_rng(4))
    b = simulate_imu(walk, np.random.default_rng(4))
    c = simulate_imu(walk, np.random.default_rng(5))
    np.testing.assert_array_equal(a.accelerometer.values, b.accelerometer.values)
    np.testing.assert_array_equal(a.rotation_vector.values, b.rotation_vector.values)
    assert not np.array_equal(a.gyroscope.values[:10], c.gyroscope.values[:10])


def test_pocketing_makes_the_still_ends_busy() -> None:
    walk = straight_walk()
    p = ImuSimParams(pocket_prob=1.0, still_start_range_s=(4.0, 4.0), still_end_range_s=(4.0, 4.0))
    log = simulate_imu(walk, np.random.default_rng(6), p)
    still = log.accelerometer.t_s < log.waypoints.t_s[0]
    pitch_top = log.accelerometer.values[still, 1] / GRAVITY_MPS2  # gravity along the phone's top
    assert np.abs(pitch_top).max() > 0.8  # vertical in the pocket
    assert abs(float(np.median(pitch_top[-20:]))) < 0.7  # in the hand before walking


# ---- the Android-log writer -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["sim.txt", "sim.txt.gz"])
def test_write_read_round_trip(tmp_path: Path, name: str) -> None:
    walk = make_sample(89, SampleSpec()).walks[0]
    log = simulate_imu(walk, np.random.default_rng(7), ImuSimParams(rate_hz=45.0, pocket_prob=1.0))
    path = write_android_log(log, tmp_path / name)
    assert path == tmp_path / name
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no temporary file left
    raw = path.read_bytes()
    assert (raw[:2] == b"\x1f\x8b") == name.endswith(".gz")
    text = (gzip.decompress(raw) if name.endswith(".gz") else raw).decode()
    lines = text.splitlines()
    assert lines[0].startswith("#\tstartTime:") and lines[-1].startswith("#\tendTime:")
    stamps = [int(line.split("\t", 1)[0]) for line in lines if not line.startswith("#")]
    assert stamps == sorted(stamps)  # sensors interleaved in time order

    back = read_android_log(path)
    for attr in ("accelerometer", "gyroscope", "magnetometer", "rotation_vector"):
        a, b = getattr(log, attr), getattr(back, attr)
        np.testing.assert_array_equal(b.t_s, a.t_s)
        np.testing.assert_allclose(b.values, a.values, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(back.waypoints.t_s, log.waypoints.t_s)
    np.testing.assert_allclose(back.waypoints.xy_m, log.waypoints.xy_m, rtol=0, atol=1e-9)
    assert dict(back.header) == dict(log.header)
    assert (back.start_time_s, back.end_time_s, back.phone_model) == (
        log.start_time_s,
        log.end_time_s,
        log.phone_model,
    )
    assert back.report.n_lines == log.report.n_lines
    assert back.report.n_header_lines == log.report.n_header_lines
    assert dict(back.report.rows_by_type) == dict(log.report.rows_by_type)
    assert back.report.n_skipped == 0
    # and the file gives the same PDR walk as the log itself
    np.testing.assert_allclose(pdr_walk(back).xy_m, pdr_walk(log).xy_m, atol=1e-6)


def test_write_flips_the_rotation_vector_sign(tmp_path: Path) -> None:
    """q and -q are one rotation; the file holds the one with w >= 0, whose w the reader recomputes."""
    log = simulate_imu(straight_walk(length_m=3.0), np.random.default_rng(8))
    q = log.rotation_vector.values
    flipped = ImuLog(
        log.accelerometer,
        log.gyroscope,
        log.magnetometer,
        SensorSeries(log.rotation_vector.t_s, -q),
        log.waypoints,
        log.report,
    )
    back = read_android_log(write_android_log(flipped, tmp_path / "flipped.txt"))
    np.testing.assert_allclose(back.rotation_vector.values, q, atol=1e-9)


def test_write_real_log_round_trip(tmp_path: Path) -> None:
    files = sorted(ILC.glob("F1/path_data_files/*.txt.gz"))
    if not files:
        pytest.skip(f"the ILC site-1 sample is missing ({ILC}); see ../shared/data/ilc-site1/README.md")
    log = read_android_log(files[0])
    back = read_android_log(write_android_log(log, tmp_path / "copy.txt.gz"))
    for attr in IMU_SERIES:
        a, b = getattr(log, attr), getattr(back, attr)
        np.testing.assert_array_equal(b.t_s, a.t_s)
        np.testing.assert_allclose(b.values, a.values, rtol=0, atol=1e-6)
    np.testing.assert_allclose(back.waypoints.xy_m, log.waypoints.xy_m, atol=1e-6)
    assert dict(back.header) == dict(log.header)
    assert back.phone_model == log.phone_model == "OPPO PBCM10"


def test_write_refuses_a_log_without_imu_events(tmp_path: Path) -> None:
    log = simulate_imu(straight_walk(length_m=3.0), np.random.default_rng(9))
    empty = ImuLog(
        SensorSeries.empty(3),
        SensorSeries.empty(3),
        SensorSeries.empty(3),
        SensorSeries.empty(4),
        log.waypoints,
        log.report,
    )
    with pytest.raises(InvalidInputError, match="no accelerometer"):
        write_android_log(empty, tmp_path / "empty.txt")
    assert not list(tmp_path.iterdir())


# ---- closed loop: room -> walk -> IMU -> PDR -> walk ------------------------------------------------

# complex rooms of the shipped data set's seed with walks of 19-28 m at surveyor speeds (1.0-1.4 m/s;
# a walker slowing hard for turns loses steps to PDR, see the module docstring).
# Over 30 IMU seeds each the largest RMSE was 0.65, 0.78, 0.56 and 0.51 m.
CLOSED_LOOP_ROOMS = (89, 189, 199, 229)
CLOSED_LOOP_SPEC = SampleSpec(family="complex", seed=0, walk=WalkSimParams(speed_range_mps=(1.0, 1.4)))


@pytest.mark.parametrize("room", CLOSED_LOOP_ROOMS)
def test_closed_loop_recovers_the_walk(room: int) -> None:
    walk = make_sample(room, CLOSED_LOOP_SPEC).walks[0]
    assert 18.0 < walk.length_m < 60.0
    log = simulate_imu(walk, np.random.default_rng(room))
    est = pdr_walk(log)
    moved, rmse = rigid_align_to_truth(est, walk, time_offset_s(log, walk))
    assert rmse < 1.0
    assert 0.6 < est.length_m / walk.length_m < 1.1
    steps = pdr_steps(log)
    walk_start_s, walk_end_s = log.waypoints.t_s[0], log.waypoints.t_s[-1]
    assert log.accelerometer.t_s[0] <= walk_start_s - 2.0  # the log stands still first
    assert steps.t_s[0] > walk_start_s  # and no step is detected before walking starts
    assert steps.t_s[-1] < walk_end_s + 1.0
    assert moved.t_s[0] < walk.t_s[0] and moved.t_s[-1] > walk.t_s[-1]


def test_closed_loop_gyroscope_fallback() -> None:
    """Without the rotation vector, PDR's heading comes from the gyroscope: as good on these walks."""
    room = CLOSED_LOOP_ROOMS[0]
    walk = make_sample(room, CLOSED_LOOP_SPEC).walks[0]
    log = simulate_imu(walk, np.random.default_rng(room))
    est = pdr_walk(log, PdrParams(use_rotation_vector=False))
    assert rigid_align_to_truth(est, walk, time_offset_s(log, walk))[1] < 1.0


def test_rigid_align_known_answer() -> None:
    walk = straight_walk(length_m=10.0)
    th = 0.7
    r = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    est = Walk(walk.t_s + 50.0, walk.xy_m @ r.T + np.array([3.0, -4.0]))
    moved, rmse = rigid_align_to_truth(est, walk, 50.0)
    assert rmse == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(moved.xy_m, walk.xy_m, atol=1e-9)
    np.testing.assert_allclose(moved.t_s, walk.t_s)
    shifted = Walk(walk.t_s, walk.xy_m + np.array([0.0, 1.0]))  # a constant offset is a translation
    assert rigid_align_to_truth(shifted, walk)[1] == pytest.approx(0.0, abs=1e-9)


# ---- parameters ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        {"rate_hz": 10.0},
        {"rate_hz": 500.0},
        {"rate_hz": math.nan},
        {"still_start_range_s": (3.0, 1.0)},
        {"still_end_range_s": (-1.0, 2.0)},
        {"step_frequency_range_hz": (0.0, 2.0)},
        {"pitch_range_rad": (0.0, 2.0)},
        {"accel_noise_std_mps2": -0.1},
        {"gyro_bias_std_radps": math.inf},
        {"mag_field_ut": 0.0},
        {"pocket_prob": 1.5},
        {"weinberg_k": 0.0},
        {"waypoint_interval_range_s": (0.0, 5.0)},
        {"walk_frame_rotation_range_rad": (0.0, math.nan)},
    ],
)
def test_bad_parameters_raise(bad: dict[str, object]) -> None:
    with pytest.raises(InvalidInputError):
        ImuSimParams(**bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):  # InvalidInputError is a ValueError
        ImuSimParams(**bad)  # type: ignore[arg-type]
