"""read_recording: which walks come out north-up (their headings comparable between recordings)."""

from pathlib import Path

import numpy as np
import pytest

from tests.common import rectangle_loop
from w2m_core.odometry import PdrParams, read_recording
from w2m_core.recordings import write_walk_csv
from w2m_core.synth.imu import simulate_imu, write_android_log
from w2m_core.types import Walk


def _slow_loop() -> Walk:
    """Two laps of a 6 x 4 m loop at 1 m/s, long enough to be a walk."""
    one = rectangle_loop(6.0, 4.0)
    xy = np.concatenate([one.xy_m, one.xy_m[1:]])
    return Walk(np.arange(len(xy)) * 0.05, xy)


@pytest.fixture(scope="module")
def android_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    log = simulate_imu(_slow_loop(), np.random.default_rng(3))
    return write_android_log(log, tmp_path_factory.mktemp("logs") / "loop.txt.gz")


def test_a_phone_log_headed_by_the_rotation_vector_is_north_up(android_log: Path) -> None:
    rec = read_recording(android_log)
    assert (rec.kind, rec.format, rec.frame.north_up) == ("imu", "android-log", True)


def test_gyroscope_headings_are_not_north_up(android_log: Path) -> None:
    assert read_recording(android_log, PdrParams(use_rotation_vector=False)).frame.north_up is False


def test_a_trajectory_file_is_not_north_up(tmp_path: Path) -> None:
    rec = read_recording(write_walk_csv(_slow_loop(), tmp_path / "walk.csv"))
    assert (rec.kind, rec.frame.north_up) == ("trajectory", False)


def test_a_log_too_short_for_a_walk_names_its_step_count(tmp_path: Path) -> None:
    """A metre and a half of walking: dead reckoning finds a few steps, too few for a walk, and says how many."""
    from w2m_core.errors import InvalidInputError
    from w2m_core.odometry import pdr_steps
    from w2m_core.recordings import read_android_log

    xy = np.c_[np.linspace(0.0, 1.5, 31), np.zeros(31)]
    log = simulate_imu(Walk(np.arange(31) * 0.05, xy), np.random.default_rng(5))
    path = write_android_log(log, tmp_path / "short.txt")
    n = pdr_steps(read_android_log(path)).n_steps
    with pytest.raises(InvalidInputError, match=rf"short\.txt: dead reckoning found {n} steps and "):
        read_recording(path)
