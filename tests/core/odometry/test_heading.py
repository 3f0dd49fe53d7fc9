"""Manhattan heading regularisation and the dominant axis of a set of headings."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.odometry import dominant_axis_rad, regularize_headings


def test_regularisation_snaps_near_headings_and_keeps_far_ones() -> None:
    h = np.deg2rad([3.0, 30.0, -88.0, 183.0])
    out = np.rad2deg(regularize_headings(h, axis_rad=0.0, threshold_deg=10.0))
    np.testing.assert_allclose(out, [0.0, 30.0, -90.0, 180.0], atol=1e-9)
    soft = np.rad2deg(regularize_headings(h, axis_rad=0.0, threshold_deg=10.0, strength=0.5))
    np.testing.assert_allclose(soft, [1.5, 30.0, -89.0, 181.5], atol=1e-9)
    assert regularize_headings(np.zeros(0)).shape == (0,)


def test_dominant_axis_estimated_from_the_walk() -> None:
    axis = np.deg2rad(20.0)
    h = axis + np.deg2rad([0, 0, 90, 90, 180, 270, 2, -2])
    assert np.rad2deg(dominant_axis_rad(h)) == pytest.approx(20.0, abs=1e-9)
    h3 = np.r_[h, axis + np.deg2rad(3.0)]
    out = regularize_headings(h3, threshold_deg=10.0)
    assert np.rad2deg(out[-1] - axis) == pytest.approx(0.0, abs=0.5)
