"""Signals on a uniform clock: the running standard deviation on known inputs."""

from __future__ import annotations

import numpy as np

from w2m_core.odometry import running_std


def test_running_std_known_values() -> None:
    np.testing.assert_allclose(running_std(np.full(20, 3.0), 5), 0.0, atol=1e-12)
    square = np.tile([1.0, -1.0], 50)  # std 1 over any even window
    np.testing.assert_allclose(running_std(square, 10)[10:-10], 1.0, atol=1e-12)
    np.testing.assert_allclose(running_std(np.arange(10.0), 1), 0.0, atol=1e-12)  # one sample
