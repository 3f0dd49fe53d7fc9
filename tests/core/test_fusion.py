import itertools

import numpy as np
import pytest

from tests.common import rectangle_loop
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.fusion import NORTH_UP_TOLERANCE_DEG, FusedWalks, fuse_walks, register_to
from w2m_core.geo import GeoAnchor, local_m_to_lonlat, lonlat_to_local_m
from w2m_core.grid import align_walk, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import FramedWalk, Walk, WalkFrame


def _move(w: Walk, deg: float, t: tuple[float, float]) -> Walk:
    th = np.deg2rad(deg)
    r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return Walk(w.t_s, w.xy_m @ r.T + np.asarray(t))


def _l_walk() -> Walk:
    """An asymmetric L-shaped loop, so registration has one answer."""
    corners = np.array([[0, 0], [5, 0], [5, 2], [2, 2], [2, 4], [0, 4], [0, 0]], float)
    pts = np.concatenate([np.linspace(a, b, 40, endpoint=False) for a, b in itertools.pairwise(corners)])
    return Walk(np.arange(len(pts)) * 0.1, pts)


@pytest.mark.parametrize("deg", [0.0, 90.0, 200.0, 33.0])
def test_a_moved_copy_registers_onto_the_first_walk(deg: float) -> None:
    w = _l_walk()
    moved = _move(w, deg, (40.0, -7.0))
    f = fuse_walks([w, moved])
    back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
    assert np.median(np.linalg.norm(back - w.xy_m, axis=1)) < 0.1
    assert f.scores[1] > 0.95


def test_fused_map_is_the_map_of_the_union() -> None:
    w = rectangle_loop(4.0, 3.0)
    f = fuse_walks([w, w])
    assert np.allclose(f.idm, fuse_walks([w]).idm, atol=0.05)


def test_no_walk_is_an_error() -> None:
    with pytest.raises(InvalidInputError, match="no walk"):
        fuse_walks([])


def test_per_walk_maps_are_kept_and_their_maximum_is_the_fused_map() -> None:
    w = _l_walk()
    f = fuse_walks([w, _move(w, 120.0, (3.0, 3.0)), _move(w, -45.0, (0.0, 9.0))])
    assert f.n_walks == 3 and f.idms.shape == (3, 64, 64)
    assert np.array_equal(f.idm, f.idms.max(axis=0))
    for g, m in zip(f.walks_grid, f.idms, strict=True):
        assert np.array_equal(m, walk_idm(g))
    assert not f.idms.flags.writeable


def test_one_walk_is_aligned_as_on_its_own() -> None:
    w = _move(_l_walk(), 25.0, (4.0, -2.0))
    f = fuse_walks([w])
    aligned, tf = align_walk(w)
    assert np.array_equal(f.walks_grid[0].xy_m, aligned.xy_m) and f.transform == tf
    assert np.array_equal(f.idm, walk_idm(aligned))


def test_the_union_of_the_walks_is_centred() -> None:
    """Two halves of a 12 m loop in one frame: the union, not the first half, is centred."""
    full = rectangle_loop(12.0, 3.0)
    n = full.n_samples // 2
    halves = [Walk(full.t_s[:n], full.xy_m[:n]), Walk(full.t_s[n:], full.xy_m[n:])]
    f = fuse_walks(halves, same_frame=True)
    pts = np.concatenate([g.xy_m for g in f.walks_grid])
    assert np.allclose((pts.min(0) + pts.max(0)) / 2, 8.0)
    # the walks keep their relative position, and each transform maps its walk to its grid copy
    assert np.allclose(f.walks_grid[1].xy_m[0] - f.walks_grid[0].xy_m[0], full.xy_m[n] - full.xy_m[0])
    for w, g, tf in zip(halves, f.walks_grid, f.transforms, strict=True):
        assert np.allclose(tf.apply(w.xy_m), g.xy_m)


def test_walks_that_together_leave_the_grid_are_an_error() -> None:
    a = rectangle_loop(8.0, 3.0)
    b = Walk(a.t_s, a.xy_m + np.array([8.0, 0.0]))
    with pytest.raises(WalkTooLargeError, match=r"together span 16\.00 m"):
        fuse_walks([a, b], same_frame=True)


def _segment(length_m: float) -> Walk:
    pts = np.c_[np.linspace(0.0, length_m, 41), np.zeros(41)]
    return Walk(np.arange(41) * 0.1, pts)


def test_an_asymmetric_walk_registers_with_a_clear_margin() -> None:
    w = _l_walk()
    reg = register_to(align_walk(w)[0], align_walk(_move(w, 130.0, (9.0, 2.0)))[0], GridParams())
    assert reg.score > 0.95 and reg.margin > 0.1


def test_a_symmetric_loop_turned_by_half_a_turn_is_the_same_placement() -> None:
    """A rectangular loop fits turned by 180 degrees just as well, but it lies on itself: no ambiguity."""
    w = rectangle_loop(5.0, 3.0)
    f = fuse_walks([w, _move(w, 180.0, (-4.0, 6.0))], min_margin=0.05)
    assert f.margins[1] > 0.05 and f.fused.all()


def test_a_short_walk_that_fits_on_any_side_is_ambiguous_and_not_fused() -> None:
    """A 2 m straight stretch lies equally well along either long side of a 6 x 3 m loop."""
    loop = rectangle_loop(6.0, 3.0)
    f = fuse_walks([loop, _move(_segment(2.0), 10.0, (30.0, 30.0))], min_margin=0.02)
    assert f.margins[1] < 0.02
    assert f.fused.tolist() == [True, False]
    # the loop's evidence only, and the walk left out keeps its best pose for drawing
    assert np.array_equal(f.idm, f.idms[0])
    assert f.walks_grid[1].n_samples == 41
    # with no threshold the same walk is fused
    assert fuse_walks([loop, _move(_segment(2.0), 10.0, (30.0, 30.0))], min_margin=0.0).fused.all()


def _u_of_loop() -> tuple[Walk, Walk]:
    """A 6 x 3 m loop and its first three sides (bottom, right, top): the U fits the loop two ways."""
    loop = rectangle_loop(6.0, 3.0)
    k = int(loop.n_samples * 15 / 18)
    return loop, Walk(loop.t_s[:k], loop.xy_m[:k])


def test_without_headings_a_u_on_a_loop_is_ambiguous() -> None:
    loop, u = _u_of_loop()
    f = fuse_walks([loop, _move(u, 10.0, (20.0, -5.0))])
    assert f.margins[1] < 0.05 and f.fused.tolist() == [True, False]


def test_north_up_walks_are_registered_within_their_heading_window() -> None:
    """An L turned round fits best turned back; said to be north-up, it may only turn 40 degrees."""
    w = _l_walk()
    moved = _move(w, 180.0, (20.0, -5.0))

    def error_m(f: FusedWalks) -> float:
        back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
        return float(np.median(np.linalg.norm(back - w.xy_m, axis=1)))

    assert error_m(fuse_walks([w, moved])) < 0.1  # the whole circle is searched
    f = fuse_walks([_north(w), _north(moved)], min_margin=0.0)
    turn = f.transforms[1].rotation_rad - f.transforms[0].rotation_rad  # walk 2's frame to walk 1's
    assert abs((np.degrees(turn) + 180.0) % 360.0 - 180.0) <= NORTH_UP_TOLERANCE_DEG + 0.5
    assert error_m(f) > 1.0


def test_only_the_frames_of_north_up_walks_narrow_the_turn() -> None:
    """One north-up walk of two is not enough: the whole circle is searched."""
    w = _l_walk()
    moved = _move(w, 180.0, (20.0, -5.0))
    f = fuse_walks([_north(w), moved])
    back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
    assert float(np.median(np.linalg.norm(back - w.xy_m, axis=1))) < 0.1


def _north(w: Walk) -> FramedWalk:
    return FramedWalk(w, WalkFrame(north_up=True))


def _geo(w: Walk, anchor: GeoAnchor | None) -> FramedWalk:
    return FramedWalk(w, WalkFrame(north_up=anchor is not None, anchor=anchor))


# georeferenced walks: placed through WGS84, then refined within a window

ANCHOR = GeoAnchor(8.5417, 47.3769)


def _anchored_elsewhere(w: Walk, east_north_m: tuple[float, float]) -> tuple[Walk, GeoAnchor]:
    """``w`` (in ANCHOR's frame) re-expressed in the frame of an anchor ``east_north_m`` away."""
    lon, lat = local_m_to_lonlat(ANCHOR, np.array([east_north_m]))[0]
    other = GeoAnchor(float(lon), float(lat))
    xy = lonlat_to_local_m(other, *local_m_to_lonlat(ANCHOR, w.xy_m).T)
    return Walk(w.t_s, xy), other


def _error_m(f: FusedWalks, moved: Walk, truth: Walk) -> float:
    back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
    return float(np.median(np.linalg.norm(back - truth.xy_m, axis=1)))


def test_a_georeference_settles_the_fit_a_symmetric_loop_allows() -> None:
    """The U fits the loop two ways (previous tests); anchored, it lands in its one true place."""
    loop, u = _u_of_loop()
    moved, anchor = _anchored_elsewhere(u, (30.0, 12.0))
    assert fuse_walks([loop, moved]).fused.tolist() == [True, False]  # ambiguous without it
    f = fuse_walks([_geo(loop, ANCHOR), _geo(moved, anchor)])
    assert f.fused.all()
    assert _error_m(f, moved, u) < 0.1


def test_the_registration_refines_a_georeference_within_its_tolerance() -> None:
    """Fixes 2 m off: a 3 m window lets the shape pull the walk back, a 1 m window does not."""
    w = _l_walk()
    moved, anchor = _anchored_elsewhere(w, (25.0, -8.0))
    lon, lat = local_m_to_lonlat(anchor, np.array([[2.0, 0.0]]))[0]
    off = GeoAnchor(float(lon), float(lat))  # says the walk lies 2 m further east than it does
    assert _error_m(fuse_walks([_geo(w, ANCHOR), _geo(moved, off)], geo_tolerance_m=3.0), moved, w) < 0.1
    held = _error_m(fuse_walks([_geo(w, ANCHOR), _geo(moved, off)], geo_tolerance_m=1.0), moved, w)
    assert 0.9 < held < 1.2
    # only a pair of anchors is used: the first walk without one leaves the search open
    assert _error_m(fuse_walks([w, _geo(moved, off)]), moved, w) < 0.1


def test_anchors_and_tolerance_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="north_up=True"):
        WalkFrame(north_up=False, anchor=ANCHOR)
    with pytest.raises(InvalidInputError, match="geo_tolerance_m"):
        fuse_walks([_geo(_l_walk(), ANCHOR), _geo(_l_walk(), ANCHOR)], geo_tolerance_m=0.0)


def test_a_registered_walk_that_would_overflow_the_grid_is_left_out() -> None:
    """A georeference 10 m off, held to 0.5 m, puts a copy of the loop beside it: the two no longer
    fit one grid, so the copy is left out (not fused) rather than the room lost."""
    loop = rectangle_loop(8.0, 3.0)
    moved, anchor = _anchored_elsewhere(loop, (30.0, 12.0))
    lon, lat = local_m_to_lonlat(anchor, np.array([[10.0, 0.0]]))[0]
    f = fuse_walks([_geo(loop, ANCHOR), _geo(moved, GeoAnchor(float(lon), float(lat)))], geo_tolerance_m=0.5)
    assert f.fused.tolist() == [True, False]
    assert np.array_equal(f.idm, f.idms[0])
    # told they share a frame, walks that do not fit together are still an error
    with pytest.raises(WalkTooLargeError):
        fuse_walks([loop, Walk(loop.t_s, loop.xy_m + np.array([10.0, 0.0]))], same_frame=True)


def _loop_from_a_door() -> Walk:
    """A closed loop round a 6 m x 3 m room from a door at its bottom-left corner back to it."""
    corners = np.array([[0.3, 0.3], [0.3, 2.7], [5.7, 2.7], [5.7, 0.3], [0.3, 0.3]], float)
    pts = np.concatenate([np.linspace(a, b, 60, endpoint=False) for a, b in itertools.pairwise(corners)])
    return Walk(np.arange(len(pts) + 1) * 0.1, np.vstack([pts, corners[-1]]))


@pytest.mark.parametrize("deg", [0.0, 71.0, 180.0, 253.0])
def test_the_walks_ends_pick_the_fit_where_entry_and_exit_meet(deg: float) -> None:
    """The loop's shape fits itself turned by half a turn about the room's centre; its ends do not.

    The second walk is the loop turned by half a turn about the room's centre (so it starts at the
    opposite corner), then moved anywhere. Registered with ``end_weight``, it is laid so that its ends
    meet the first walk's ends: the door where both began (by its shape alone, it is laid turned
    round at 0 and 253 degrees).
    """
    w = _loop_from_a_door()
    centre = np.array([3.0, 1.5])
    turned = Walk(w.t_s, 2 * centre - w.xy_m)  # the same loop, walked from the opposite corner
    moved = _move(turned, deg, (25.0, 12.0))
    f = fuse_walks([w, moved], min_margin=0.0, end_weight=1.0)
    back = f.transform.apply_inverse(f.transforms[1].apply(moved.xy_m))
    assert np.linalg.norm(back[0] - w.xy_m[0]) < 0.15 and np.linalg.norm(back[-1] - w.xy_m[-1]) < 0.15
    with pytest.raises(InvalidInputError, match="end_weight"):
        fuse_walks([w, moved], end_weight=-1.0)
