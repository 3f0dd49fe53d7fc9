import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import box

from tests.common import rectangle_loop, straight_walk
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.pipeline import BASELINE_VERSION, plan_many, plan_walks, prepare_walk
from w2m_core.types import Walk


def _rot(deg: float) -> np.ndarray:
    t = np.deg2rad(deg)
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


def test_plan_of_rectangle_loop_is_in_the_walk_frame() -> None:
    walk = rectangle_loop(4.0, 3.0)
    plan = plan_walks([walk])
    assert plan.model_version == BASELINE_VERSION
    assert plan.n_walks == 1
    # the footprint covers the walk and is close to the walked rectangle grown by the wall offset
    assert plan.footprint.buffer(1e-6).contains(box(0, 0, 4, 3))
    assert plan.footprint.area < box(-1, -1, 5, 4).area
    for door in plan.doors:
        assert plan.footprint.boundary.distance(door) < 1e-6
    assert all(0 <= c <= 1 for c in (plan.footprint_confidence, *plan.door_confidences))


@pytest.mark.parametrize("deg", [90.0, 180.0, 37.0, -12.0])
def test_rotated_and_shifted_walk_gives_rotated_and_shifted_plan(deg: float) -> None:
    walk = rectangle_loop(4.0, 3.0)
    p0 = plan_walks([walk])
    moved = Walk(walk.t_s + 50.0, walk.xy_m @ _rot(deg).T + [100.0, -50.0])
    p1 = plan_walks([moved])
    expected = affinity.translate(affinity.rotate(p0.footprint, deg, origin=(0, 0)), 100.0, -50.0)
    assert p1.footprint.symmetric_difference(expected).area < 1e-6
    exp_furn = affinity.translate(affinity.rotate(p0.furniture, deg, origin=(0, 0)), 100.0, -50.0)
    assert p1.furniture.symmetric_difference(exp_furn).area < 1e-4  # furniture is snapped to 1 µm


def test_shifting_time_changes_nothing() -> None:
    walk = rectangle_loop(5.0, 2.5)
    p0 = plan_walks([walk])
    p1 = plan_walks([Walk(walk.t_s + 1e6, walk.xy_m)])
    assert p0.footprint.equals(p1.footprint)
    assert len(p0.doors) == len(p1.doors)


def test_batch_equals_one_by_one() -> None:
    walks = [rectangle_loop(4.0, 3.0), rectangle_loop(6.0, 2.0)]
    batch = plan_many([[w] for w in walks])
    for w, p in zip(walks, batch, strict=True):
        assert plan_walks([w]).footprint.equals(p.footprint)


def test_prepare_walk_centres_the_walk() -> None:
    prep = prepare_walk(rectangle_loop(4.0, 3.0))
    lo, hi = prep.walk_grid.xy_m.min(0), prep.walk_grid.xy_m.max(0)
    assert np.allclose((lo + hi) / 2, 8.0)
    assert prep.idm.shape == (64, 64)
    # the loop runs along cell edges (x = 6, 10; y = 6.5, 9.5 m), 0.125 m from the nearest centres
    assert prep.idm.max() == pytest.approx(0.75)


def test_bad_inputs() -> None:
    with pytest.raises(InvalidInputError, match="no walk"):
        plan_walks([])
    with pytest.raises(WalkTooLargeError):
        plan_walks([straight_walk(30.0)])
    with pytest.raises(InvalidInputError, match="not supported yet"):
        plan_walks([rectangle_loop(), rectangle_loop()])
