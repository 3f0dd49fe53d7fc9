"""Room orientation from the footprint network's confidence (w2m_core.orientation)."""

from pathlib import Path

import numpy as np
import pytest
import torch
from numpy.typing import NDArray
from shapely.geometry import Polygon

import w2m_core
from storage.models import load_cascade
from w2m_core.cascade import CascadeModels
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import align_walk, dominant_orientation_rad, resample_polyline, walk_idm
from w2m_core.nn import UNet, walk_channels
from w2m_core.orientation import (
    SCORES,
    OrientationSearchParams,
    fold_quarter_rad,
    min_area_rectangle_rad,
    orientation_candidates_rad,
    score_interior_maps,
    search_orientation_rad,
    search_orientations_by_score_rad,
    search_orientations_rad,
)
from w2m_core.params import GridParams
from w2m_core.testing import moved_walk
from w2m_core.types import Walk

GRID = GridParams()
SHIPPED = Path(w2m_core.__file__).resolve().parent / "weights" / "cascade-v1"  # single-map footprint net
RECTANGLE = [(0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)]
L_ROOM = [(0.0, 0.0), (7.0, 0.0), (7.0, 3.0), (3.0, 3.0), (3.0, 6.0), (0.0, 6.0)]


@pytest.fixture(scope="module")
def shipped() -> CascadeModels:
    torch.set_num_threads(1)
    return load_cascade(SHIPPED)


def _idm_input(walk_grid: Walk) -> NDArray[np.float32]:
    return walk_idm(walk_grid, GRID)[None]


def _tour(room: list[tuple[float, float]], inset_m: float = 0.6) -> Walk:
    """A loop 0.6 m inside the room's walls, corners rounded (radius 0.3 m), at 1 m/s."""
    ring = Polygon(room).buffer(-inset_m).buffer(-0.3).buffer(0.3)
    xy = resample_polyline(np.asarray(ring.exterior.coords), 0.1)
    return Walk(np.arange(len(xy), dtype=np.float64) * 0.1, xy)


def _fold_deg(a_rad: float) -> float:
    return float(abs(np.degrees(fold_quarter_rad(a_rad))))


@pytest.mark.parametrize("room", [RECTANGLE, L_ROOM], ids=["rectangle", "L"])
@pytest.mark.parametrize("angle_deg", [0.0, 17.0, -30.0, 40.0])
def test_search_finds_the_turn_of_a_tour(
    shipped: CascadeModels, room: list[tuple[float, float]], angle_deg: float
) -> None:
    walk = moved_walk(_tour(room), angle_deg, (1.3, -2.0))
    params = OrientationSearchParams(temperature=shipped.temperatures["interior"])
    est = search_orientation_rad(walk, shipped.footprint, _idm_input, GRID, params)
    assert -np.pi / 4 <= est < np.pi / 4
    assert _fold_deg(est - np.radians(angle_deg)) <= 2.0
    walk_grid, transform = align_walk(walk, GRID, rotation_rad=-est)  # the meaning of the answer
    assert _fold_deg(transform.rotation_rad + np.radians(angle_deg)) <= 2.0
    assert _fold_deg(dominant_orientation_rad(walk_grid.xy_m)) <= 2.0


def test_batch_equals_one_by_one(shipped: CascadeModels) -> None:
    walks = [moved_walk(_tour(RECTANGLE), a, (0.0, 0.0)) for a in (10.0, -25.0)]
    params = OrientationSearchParams(coarse_step_deg=9.0, batch_size=7)  # chunks split the walks
    batch = search_orientations_rad(walks, shipped.footprint, _idm_input, GRID, params)
    single = [search_orientation_rad(w, shipped.footprint, _idm_input, GRID, params) for w in walks]
    np.testing.assert_allclose(batch, single, atol=1e-12)
    by_score = search_orientations_by_score_rad(walks, shipped.footprint, _idm_input, GRID, params, SCORES)
    assert set(by_score) == set(SCORES)
    np.testing.assert_allclose(by_score[params.score], batch, atol=1e-12)


def test_four_channel_network_and_input() -> None:
    torch.manual_seed(0)
    net = UNet(4, 2, width=4).eval()
    walk = moved_walk(_tour(RECTANGLE), 12.0, (0.0, 0.0))
    est = search_orientation_rad(walk, net, lambda w: walk_channels(w, GRID), GRID)
    assert -np.pi / 4 <= est < np.pi / 4


def test_candidates_hold_the_cheap_estimators() -> None:
    walk = moved_walk(_tour(L_ROOM), 31.3, (2.0, 1.0))
    params = OrientationSearchParams(coarse_step_deg=5.0)
    cand = orientation_candidates_rad(walk.xy_m, params)
    assert np.all(np.diff(cand) > 0)
    assert cand.min() >= -np.pi / 4 and cand.max() < np.pi / 4
    for sweep_deg in (-45.0, 0.0, 40.0):
        assert np.min(np.abs(cand - np.radians(sweep_deg))) < 1e-9
    for cheap in (dominant_orientation_rad(walk.xy_m), min_area_rectangle_rad(walk.xy_m)):
        assert np.min(np.abs(cand - cheap)) < 1e-9
    assert 18 <= len(cand) <= 20
    assert (
        abs(np.degrees(min_area_rectangle_rad(moved_walk(_tour(RECTANGLE), 31.3, (0, 0)).xy_m)) - 31.3) < 0.5
    )


def test_fold_quarter() -> None:
    np.testing.assert_allclose(
        fold_quarter_rad(np.radians([0.0, 45.0, -45.0, 100.0, -170.0])), np.radians([0, -45, -45, 10, 10])
    )


def test_scores_known_values() -> None:
    n = 16
    jj, ii = np.meshgrid(np.arange(n), np.arange(n))
    square = ((ii >= 4) & (ii < 12) & (jj >= 4) & (jj < 12)).astype(np.float32)
    diamond = (np.abs(ii - 7.5) + np.abs(jj - 7.5) <= 5).astype(np.float32)
    p = np.clip(np.stack([square, diamond, np.full((n, n), 0.5, np.float32)]), 0.01, 0.99)
    everywhere = np.ones((3, n, n), bool)
    manhattan = score_interior_maps(p, everywhere, "manhattan")
    assert manhattan[0] < 0.2 < 0.8 < manhattan[1]
    assert manhattan[2] == np.inf  # a flat map has no edges to judge
    entropy = score_interior_maps(p, everywhere, "entropy")
    assert entropy[2] == pytest.approx(1.0)
    assert entropy[0] == pytest.approx(-(0.01 * np.log2(0.01) + 0.99 * np.log2(0.99)), rel=1e-5)
    regularised = score_interior_maps(p[:1], everywhere[:1], "regularised")
    assert regularised[0] == pytest.approx(0.01, abs=1e-6)  # the square is its own regularisation
    assert score_interior_maps(p, np.zeros((3, n, n), bool), "entropy").tolist() == [np.inf] * 3


@pytest.mark.parametrize(
    "xy",
    [np.zeros((5, 2)), np.ones((1, 2)), np.array([[0.0, 0.0], [np.nan, 1.0]]), np.zeros((4, 3))],
    ids=["stationary", "one point", "nan", "three columns"],
)
def test_bad_walk_raises(xy: NDArray[np.float64]) -> None:
    with pytest.raises(InvalidInputError):
        orientation_candidates_rad(xy)


def test_stationary_walk_raises_in_search(shipped: CascadeModels) -> None:
    walk = Walk(np.arange(4.0), np.full((4, 2), 3.0))
    with pytest.raises(InvalidInputError, match="two distinct points"):
        search_orientation_rad(walk, shipped.footprint, _idm_input)


def test_module_and_input_checks(shipped: CascadeModels) -> None:
    walk = _tour(RECTANGLE)
    net = UNet(1, 2, width=4)  # training mode
    with pytest.raises(InvalidInputError, match="training mode"):
        search_orientation_rad(walk, net, _idm_input)
    with pytest.raises(InvalidInputError, match="make_input returned shape"):
        search_orientation_rad(walk, shipped.footprint, lambda w: walk_idm(w, GRID))
    too_big = Walk(np.arange(2.0), np.array([[0.0, 0.0], [40.0, 0.0]]))
    with pytest.raises(WalkTooLargeError):
        search_orientation_rad(too_big, shipped.footprint, _idm_input)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"coarse_step_deg": 0.0},
        {"refine_step_deg": 50.0},
        {"refine_span_deg": -1.0},
        {"score": "iou"},
        {"reach_m": 0.0},
        {"batch_size": 0},
    ],
)
def test_bad_params_raise(kwargs: dict[str, object]) -> None:
    with pytest.raises(InvalidInputError):
        OrientationSearchParams(**kwargs)  # type: ignore[arg-type]
