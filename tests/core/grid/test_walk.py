import numpy as np
import pytest

from tests.common import rectangle_loop, straight_walk, unsorted_time, walk_with_nan
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import align_walk, dominant_orientation_rad, inverse_distance_map, resample_polyline
from w2m_core.grid._walk import _peak_bin, _vote_scores
from w2m_core.params import GridParams
from w2m_core.types import RigidTransform, Walk


def _rot(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def test_idm_known_values() -> None:
    # A horizontal path along y = 0.125 (the centre line of row 0) on an 8 x 8 grid of 0.25 m.
    idm = inverse_distance_map(np.array([[0.0, 0.125], [2.0, 0.125]]), 8, 0.25, 0.5)
    assert np.allclose(idm[0], 1.0)  # on the path
    assert np.allclose(idm[1], 0.5)  # 0.25 m away
    assert np.allclose(idm[2:], 0.0)  # 0.5 m and beyond


def test_idm_uses_the_polyline_not_only_samples() -> None:
    # Two samples 2 m apart: a cell half way is on the segment, far from both samples.
    idm = inverse_distance_map(np.array([[0.125, 1.125], [2.125, 1.125]]), 16, 0.25, 0.5)
    assert idm[4, 4] == pytest.approx(1.0)


def test_idm_of_a_single_point_is_a_cone() -> None:
    idm = inverse_distance_map(np.array([[1.125, 1.125]]), 16, 0.25, 0.5)
    assert idm[4, 4] == pytest.approx(1.0)
    assert idm[4, 5] == pytest.approx(0.5)
    assert idm[5, 5] == pytest.approx(1 - np.sqrt(2) * 0.25 / 0.5)
    assert idm[4, 6] == 0.0


def test_idm_rejects_nan() -> None:
    with pytest.raises(InvalidInputError, match="NaN"):
        inverse_distance_map(np.array([[0.0, np.nan]]))


@pytest.mark.parametrize("theta_deg", [0.0, 10.0, 30.0, -40.0, 44.0, 60.0, 135.0])
def test_dominant_orientation_of_rotated_rectangle(theta_deg: float) -> None:
    th = np.deg2rad(theta_deg)
    xy = rectangle_loop(4.0, 3.0).xy_m @ _rot(th).T
    est = dominant_orientation_rad(xy)
    expected = (th + np.pi / 4) % (np.pi / 2) - np.pi / 4
    diff = (est - expected + np.pi / 4) % (np.pi / 2) - np.pi / 4
    assert abs(diff) < np.deg2rad(0.5)


def test_dominant_orientation_ignores_a_diagonal_shortcut() -> None:
    loop = rectangle_loop(6.0, 4.0).xy_m
    diag = np.linspace([0, 0], [3, 2.5], 60)
    est = dominant_orientation_rad(np.vstack([loop, diag]))
    assert abs(est) < np.deg2rad(2.0)


def test_align_walk_round_trip_and_centring() -> None:
    th = np.deg2rad(25.0)
    w = Walk(rectangle_loop().t_s, rectangle_loop().xy_m @ _rot(th).T + [100.0, -40.0])
    aligned, tf = align_walk(w)
    lo, hi = aligned.xy_m.min(axis=0), aligned.xy_m.max(axis=0)
    assert np.allclose((lo + hi) / 2, 8.0)
    assert np.allclose(np.sort(hi - lo), [3.0, 4.0], atol=1e-6)
    assert np.allclose(tf.apply_inverse(aligned.xy_m), w.xy_m, atol=1e-9)
    assert np.array_equal(aligned.t_s, w.t_s)


def test_rotated_and_shifted_walk_gives_same_aligned_walk_up_to_quarter_turns() -> None:
    base = rectangle_loop(5.0, 2.0)
    a0, _ = align_walk(base)
    moved = Walk(base.t_s + 1000.0, base.xy_m @ _rot(np.deg2rad(90 + 17)).T + [3.0, 4.0])
    a1, _ = align_walk(moved)
    ext0 = a0.xy_m.max(0) - a0.xy_m.min(0)
    ext1 = a1.xy_m.max(0) - a1.xy_m.min(0)
    assert np.allclose(np.sort(ext0), np.sort(ext1), atol=1e-6)


def test_walk_larger_than_grid_is_an_error_not_a_crop() -> None:
    with pytest.raises(WalkTooLargeError, match="split the walk"):
        align_walk(straight_walk(20.0))
    assert isinstance(WalkTooLargeError("x"), ValueError)


@pytest.mark.parametrize("outlier_m", [1e308, 1e4, 40.0], ids=["1e308", "10 km", "40 m"])
def test_a_far_outlier_is_refused_at_once(outlier_m: float) -> None:
    """One finite sample far away: the early check's typed error (its advice names the outlier)."""
    walk = rectangle_loop(4.0, 3.0)
    xy = walk.xy_m.copy()
    xy[len(xy) // 2] = (outlier_m, -outlier_m)
    with pytest.raises(WalkTooLargeError, match="outlying samples"):
        align_walk(Walk(walk.t_s, xy))


def test_the_early_check_refuses_no_walk_that_fits() -> None:
    """A 13.5 m diagonal walk fits the grid turned by 45 degrees: it passes (box diagonal 13.5 m)."""
    d = 13.5 / np.sqrt(2)
    x = np.linspace(0.0, d, 200)
    aligned, _ = align_walk(Walk(np.arange(200) * 0.1, np.c_[x, x]))
    assert np.ptp(aligned.xy_m, axis=0).max() <= 15.0


def test_walk_just_fitting_is_accepted() -> None:
    p = GridParams()
    usable = p.size_m - 2 * p.margin_cells * p.cell_size_m
    aligned, _ = align_walk(straight_walk(usable - 0.01))
    assert aligned.xy_m[:, 0].min() >= p.margin_cells * p.cell_size_m


def test_transform_compose() -> None:
    a = RigidTransform(0.3, (1.0, 2.0), (5.0, 5.0))
    b = RigidTransform(-1.1, (0.5, -2.0), (3.0, 1.0))
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [-3.0, 4.0]])
    assert np.allclose(a.compose(b).apply(pts), a.apply(b.apply(pts)))


def test_resample_polyline_spacing() -> None:
    pts = resample_polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.25)
    assert len(pts) == 9
    assert np.allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), 0.25)


def test_walk_rejects_nan_and_unsorted_time_and_one_sample() -> None:
    with pytest.raises(InvalidInputError, match="NaN"):
        Walk(*walk_with_nan())
    with pytest.raises(InvalidInputError, match="not strictly increasing at sample 3"):
        Walk(*unsorted_time())
    with pytest.raises(InvalidInputError, match="at least two samples"):
        Walk(np.array([0.0]), np.zeros((1, 2)))


PHI = np.linspace(-np.pi, np.pi, 720, endpoint=False)


@pytest.mark.parametrize("seed", range(20))
def test_the_vote_peak_is_the_full_argmax_for_random_votes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3000))
    theta = rng.uniform(-np.pi, np.pi, n) if seed % 2 else rng.normal(0.3, 0.05, n)
    w = rng.uniform(0.5, 1.0, n)
    assert _peak_bin(theta, w, PHI, 20.0) == int(np.argmax(_vote_scores(theta, w, PHI, 20.0)))


def test_the_vote_peak_breaks_a_tie_between_two_bins_as_the_full_argmax() -> None:
    """Votes mirrored about the midpoint of two bins: equal scores there but for rounding."""
    mid = 0.5 * (PHI[400] + PHI[401])
    offsets = np.array([0.01, 0.03, 0.2])
    theta = np.r_[mid - offsets, mid + offsets]
    w = np.ones_like(theta)
    full = _vote_scores(theta, w, PHI, 20.0)
    assert abs(full[400] - full[401]) < 1e-12 * full.max()
    assert _peak_bin(theta, w, PHI, 20.0) == int(np.argmax(full)) in (400, 401)


@pytest.mark.parametrize("kappa", [0.0, 1.0, 20.0, 400.0])
def test_the_vote_peak_holds_for_blunt_and_sharp_kernels(kappa: float) -> None:
    rng = np.random.default_rng(3)
    theta, w = rng.normal(-1.0, 0.2, 500), rng.uniform(0.1, 1.0, 500)
    assert _peak_bin(theta, w, PHI, kappa) == int(np.argmax(_vote_scores(theta, w, PHI, kappa)))
