import hashlib
import itertools

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import box

from tests.common import rectangle_loop, straight_walk
from w2m_core.baseline import BASELINE_VERSION, heuristic_method, heuristic_plan_grid, merge_heuristic_grids
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.pipeline import (
    plan_many,
    plan_prepared,
    plan_walks,
    prepare_walk,
    prepare_walks,
)
from w2m_core.testing import assert_plan_follows_motion
from w2m_core.types import Plan, PreparedRoom, RoomRegistration, Walk


def _rot(deg: float) -> np.ndarray:
    t = np.deg2rad(deg)
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


def _move(w: Walk, deg: float, shift: tuple[float, float]) -> Walk:
    return Walk(w.t_s, w.xy_m @ _rot(deg).T + np.asarray(shift))


def _l_walk() -> Walk:
    """An asymmetric L-shaped loop (5 x 4 m), so registration has one answer."""
    corners = np.array([[0, 0], [5, 0], [5, 2], [2, 2], [2, 4], [0, 4], [0, 0]], float)
    pts = np.concatenate([np.linspace(a, b, 40, endpoint=False) for a, b in itertools.pairwise(corners)])
    return Walk(np.arange(len(pts)) * 0.1, pts)


def _iou(a: shapely.Geometry, b: shapely.Geometry) -> float:
    return float(a.intersection(b).area / a.union(b).area)


def plan_digest(plan: Plan) -> str:
    """A short hash of everything a plan says (grid labels, geometry to 1 µm, confidences, transform)."""
    h = hashlib.sha256()
    for a in (plan.grid.cells, plan.grid.seg_h, plan.grid.seg_v):
        h.update(np.ascontiguousarray(a).tobytes())
    for g in (plan.footprint, *plan.doors, plan.furniture):
        h.update(np.round(shapely.get_coordinates(g), 6).tobytes())
    confs = [plan.footprint_confidence, *plan.door_confidences, *plan.furniture_confidences]
    h.update(np.round(confs, 6).tobytes())
    h.update(np.round(plan.transform.matrix, 9).tobytes())
    return h.hexdigest()[:16]


# Digests of one-walk heuristic plans, recorded with the code before several walks were supported.
ONE_WALK_DIGESTS = {
    "rect": "5c2e0643119139e9",
    "rect_moved": "696fede8fda09b6f",
    "l": "8a6d01d8e9b4ed7d",
}


def _one_walk_cases() -> dict[str, Walk]:
    return {
        "rect": rectangle_loop(4.0, 3.0),
        "rect_moved": _move(rectangle_loop(6.0, 2.0), 30.0, (12.0, -3.0)),
        "l": _l_walk(),
    }


@pytest.mark.parametrize("case", sorted(ONE_WALK_DIGESTS))
def test_one_walk_plans_are_unchanged(case: str) -> None:
    walk = _one_walk_cases()[case]
    plan = plan_walks([walk])
    assert plan_digest(plan) == ONE_WALK_DIGESTS[case]
    assert plan.n_walks == 1 and len(plan.walks_grid) == 1 and plan.extra == {}
    (batched,) = plan_many([[walk]])
    assert plan_digest(batched) == ONE_WALK_DIGESTS[case]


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
    # the shared invariance assert says the same (the heuristic's doors are not invariant: a quarter
    # turn of this loop gives 2 doors instead of 3, see docs/benchmarks.md)
    assert_plan_follows_motion(lambda w: plan_walks([w]), walk, deg, (100.0, -50.0), dt_s=50.0, doors=False)


def test_the_invariance_assert_catches_a_plan_that_does_not_follow() -> None:
    with pytest.raises(AssertionError, match="footprint did not follow"):
        assert_plan_follows_motion(
            lambda w: plan_walks([rectangle_loop(4.0, 3.0)]), rectangle_loop(), 90.0, (5.0, 0.0)
        )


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


def test_prepare_walks_of_one_walk_is_prepare_walk() -> None:
    w = _l_walk()
    one, ref = prepare_walks([w]), prepare_walk(w)
    assert np.array_equal(one.idm, ref.idm) and np.array_equal(one.walk_grid.xy_m, ref.walk_grid.xy_m)
    assert one.n_walks == 1 and one.walks_grid == (one.walk_grid,)
    assert np.array_equal(one.idms, one.idm[None])
    assert not one.idm.flags.writeable


def test_prepared_walks_of_a_room_are_consistent() -> None:
    w = _l_walk()
    p = prepare_walks([w, _move(w, 90.0, (20.0, 5.0)), _move(w, -20.0, (-3.0, 1.0))])
    assert p.n_walks == 3 and p.walks_grid[0] is p.walk_grid
    assert p.idms.shape == (3, 64, 64)
    assert np.array_equal(p.idm, p.idms.max(axis=0))
    # the first walk comes back to its own frame through the transform
    assert np.allclose(p.transform.apply_inverse(p.walk_grid.xy_m), w.xy_m)
    # every registered walk lies on the first one
    for g in p.walks_grid[1:]:
        assert np.median(np.linalg.norm(g.xy_m - p.walk_grid.xy_m, axis=1)) < 0.1


def test_prepared_room_rejects_mismatched_maps() -> None:
    p = prepare_walk(rectangle_loop())
    with pytest.raises(InvalidInputError, match="walk_idms"):
        PreparedRoom(p.walk_grid, p.transform, p.idm, walks_grid=(p.walk_grid, p.walk_grid))
    with pytest.raises(InvalidInputError, match="start with walk_grid"):
        PreparedRoom(p.walk_grid, p.transform, p.idm, walks_grid=(rectangle_loop(),))
    with pytest.raises(InvalidInputError, match="registration is of 2 walks"):
        PreparedRoom(p.walk_grid, p.transform, p.idm, registration=RoomRegistration.unregistered(2))


@pytest.mark.parametrize("walk", [_l_walk(), rectangle_loop(4.0, 3.0)], ids=["l", "rect"])
def test_a_rotated_and_shifted_second_walk_gives_the_one_walk_plan(walk: Walk) -> None:
    one = plan_walks([walk])
    two = plan_walks([walk, _move(walk, 90.0, (30.0, -12.0))])
    assert two.n_walks == 2 and len(two.walks_grid) == 2
    assert _iou(one.footprint, two.footprint) > 0.9  # in the first walk's frame
    assert two.footprint.buffer(0.3).contains(shapely.LineString(walk.xy_m))
    assert two.registration is not None and two.registration.scores.shape == (2,)
    assert one.registration is None


def test_the_plan_of_several_walks_is_in_the_first_walks_frame() -> None:
    w = _l_walk()
    moved_first = _move(w, 37.0, (100.0, -50.0))
    p0 = plan_walks([w, _move(w, 90.0, (5.0, 5.0))])
    p1 = plan_walks([moved_first, _move(w, 90.0, (5.0, 5.0))])
    expected = affinity.translate(affinity.rotate(p0.footprint, 37.0, origin=(0, 0)), 100.0, -50.0)
    assert _iou(p1.footprint, expected) > 0.9


def test_walks_sharing_a_frame_skip_registration() -> None:
    a = _l_walk()
    b = Walk(a.t_s, a.xy_m[::-1] + np.array([0.1, 0.0]))  # the same loop, walked back, 10 cm to the side
    p = prepare_walks([a, b], same_frame=True)
    assert np.allclose(p.walks_grid[1].xy_m - p.walks_grid[0].xy_m[::-1], [0.1, 0.0])
    assert np.all(p.walk_registration.scores == 1.0)


def test_several_walks_cover_more_of_the_room() -> None:
    """Two halves of a 6 x 3 m loop, in one frame: the fused plan covers both."""
    full = rectangle_loop(6.0, 3.0)
    n = full.n_samples // 2
    left, right = Walk(full.t_s[:n], full.xy_m[:n]), Walk(full.t_s[n:], full.xy_m[n:])
    fused = plan_walks([left, right], same_frame=True)
    assert fused.footprint.area > max(plan_walks([left]).footprint.area, plan_walks([right]).footprint.area)
    assert fused.footprint.buffer(0.3).contains(shapely.LineString(full.xy_m))


def test_plan_many_mixes_rooms_of_one_and_several_walks() -> None:
    calls: list[list[int]] = []

    def counting(prepared, params):  # type: ignore[no-untyped-def]
        calls.append([p.n_walks for p in prepared])
        return heuristic_method(prepared, params)

    w, r = _l_walk(), rectangle_loop(5.0, 2.0)
    rooms = [[w], [w, _move(w, 90.0, (3.0, 4.0)), _move(w, 180.0, (-2.0, 0.0))], [r]]
    plans = plan_many(rooms, counting, "test")
    assert calls == [[1, 3, 1]]  # the method ran once, on the whole batch
    assert [p.n_walks for p in plans] == [1, 3, 1]
    assert plan_digest(plans[0]) == plan_digest(plan_walks([w], counting, "test"))
    assert plan_digest(plans[2]) == plan_digest(plan_walks([r], counting, "test"))
    assert _iou(plans[1].footprint, plans[0].footprint) > 0.9


def test_merging_a_heuristic_plan_with_itself_gives_it_back() -> None:
    g = heuristic_plan_grid(prepare_walk(_l_walk()).walk_grid.xy_m)
    m = merge_heuristic_grids([g, g])
    for name in ("cells", "seg_h", "seg_v"):
        assert np.array_equal(getattr(m, name), getattr(g, name))
    with pytest.raises(InvalidInputError, match="no plan"):
        merge_heuristic_grids([])


def test_bad_inputs() -> None:
    with pytest.raises(InvalidInputError, match="no walk"):
        plan_walks([])
    with pytest.raises(InvalidInputError, match="room 1: no walk"):
        plan_many([[rectangle_loop()], []])
    with pytest.raises(WalkTooLargeError):
        plan_walks([straight_walk(30.0)])
    with pytest.raises(WalkTooLargeError):
        plan_walks([rectangle_loop(), straight_walk(30.0)])


def test_walks_that_together_do_not_fit_the_grid() -> None:
    """Two 10 m walks that each fit, but 12 m apart in their shared frame: 22 m do not."""
    a = straight_walk(10.0)
    b = Walk(a.t_s, a.xy_m + np.array([12.0, 0.0]))
    with pytest.raises(WalkTooLargeError, match="together"):
        plan_walks([a, b], same_frame=True)
    with pytest.raises(WalkTooLargeError, match="together"):
        plan_many([[rectangle_loop()], [a, b]], same_frame=True)


def test_a_walk_that_does_not_register_clearly_is_recorded_but_not_fused() -> None:
    loop = rectangle_loop(6.0, 3.0)
    segment = Walk(np.arange(41) * 0.1, np.c_[np.linspace(0.0, 2.0, 41), np.zeros(41)])
    p = prepare_walks([loop, _move(segment, 10.0, (30.0, 30.0))], min_margin=0.02)
    assert p.fused_mask.tolist() == [True, False]
    assert p.evidence_walks == (p.walk_grid,) and p.evidence_idms.shape == (1, 64, 64)
    plan, alone = plan_prepared([p])[0], plan_walks([loop])
    assert plan.n_walks == 2 and len(plan.walks_grid) == 2  # both walks are on record
    assert plan.registration is not None and plan.registration.walks_not_fused == (1,)
    props = plan.registration.to_properties()
    assert props["walks_not_fused"] == [1] and props["registration_margins"][0] is None
    assert _iou(plan.footprint, alone.footprint) > 0.99  # the plan is the loop's alone
