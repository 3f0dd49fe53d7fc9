"""Frames of a room: walk frames, registrations, and placing plans and walks in the room."""

from __future__ import annotations

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import LineString, Point

from w2m_core.errors import InvalidInputError
from w2m_core.frames import place_walks_in_room, plan_in_frame, registered_to_first, walks_on_plan_grid
from w2m_core.geo import Georeference
from w2m_core.pipeline import plan_walks
from w2m_core.testing import moved_walk, rectangle_loop
from w2m_core.types import FramedWalk, GeoAnchor, RigidTransform, RoomRegistration, WalkFrame, framed

TURN = RigidTransform(0.5, (1.0, 2.0), (10.0, -3.0))
ANCHOR = GeoAnchor(8.5418, 47.3770)


def test_rigid_transform_inverse_compose_and_identity() -> None:
    p = np.array([[1.0, 2.0], [-3.0, 0.5]])
    assert np.allclose(TURN.inverse().apply(TURN.apply(p)), p)
    assert np.allclose(TURN.compose(TURN.inverse()).apply(p), p)
    assert np.allclose(TURN.apply_inverse(TURN.apply(p)), p)
    assert RigidTransform().is_identity and not TURN.is_identity
    assert TURN.inverse().inverse() == TURN


def test_a_walk_frame_with_an_anchor_is_north_up() -> None:
    assert WalkFrame(True, ANCHOR).anchor == ANCHOR
    with pytest.raises(InvalidInputError, match="north_up=True"):
        WalkFrame(False, ANCHOR)
    w = rectangle_loop()
    assert framed(w).frame == WalkFrame() and framed(w).walk is w
    f = FramedWalk(w, WalkFrame(north_up=True))
    assert framed(f) is f


def test_a_registration_checks_its_arrays() -> None:
    r = RoomRegistration(np.array([1.0, 0.7]), np.array([np.inf, 0.01]), np.array([True, False]))
    assert r.n_walks == 2 and r.walks_not_fused == (1,)
    assert r.to_properties() == {
        "registration_scores": [1.0, 0.7],
        "registration_margins": [None, 0.01],
        "walks_not_fused": [1],
    }
    with pytest.raises(InvalidInputError, match="always fused"):
        RoomRegistration(np.ones(2), np.ones(2), np.array([False, True]))
    with pytest.raises(InvalidInputError, match="arrays of one w"):
        RoomRegistration(np.ones(2), np.ones(3), np.ones(2, bool))


def test_placing_walks_composes_their_registration_with_the_first_walks_frame() -> None:
    kept, to_first = RigidTransform(0.2, (0.0, 0.0), (4.0, 4.0)), RigidTransform(-1.0, (1.0, 0.0), (0.0, 1.0))
    frames = [WalkFrame(to_room=TURN), WalkFrame(to_room=kept), WalkFrame()]
    placement = place_walks_in_room(frames, [RigidTransform(), None, to_first])
    assert placement.plan_to_room == TURN
    assert placement.walk_to_room[0] is None and placement.walk_to_room[1] is None  # kept as they are
    assert np.allclose(placement.walk_to_room[2].matrix, TURN.matrix @ to_first.matrix)
    assert place_walks_in_room(frames[:1]).walk_to_room == (None,)
    with pytest.raises(InvalidInputError, match="one per walk"):
        place_walks_in_room(frames, [None])


def test_an_anchored_first_walk_in_a_georeferenced_room_is_placed_by_its_anchor() -> None:
    room = Georeference(8.5417, 47.3769, heading_deg=90.0)
    placement = place_walks_in_room([WalkFrame(True, ANCHOR, TURN)], None, room)
    assert placement.plan_to_room == room.frame_of(ANCHOR) == placement.walk_to_room[0]
    # without a georeference the stored frame stays
    assert place_walks_in_room([WalkFrame(True, ANCHOR, TURN)]).plan_to_room == TURN


def test_a_plan_moved_into_a_frame() -> None:
    plan = plan_walks([rectangle_loop(5.0, 3.0)])
    assert plan_in_frame(plan, RigidTransform()) is plan
    moved = plan_in_frame(plan, TURN)
    expected = affinity.affine_transform(plan.footprint, TURN.shapely_coefficients())
    assert moved.footprint.equals_exact(expected, 1e-9)
    assert len(moved.doors) == len(plan.doors) and moved.door_confidences == plan.door_confidences
    # the same grid: a point of the walk frame and its image in the new frame land on one grid point
    p = np.array([[1.0, 1.0]])
    assert np.allclose(moved.transform.apply(TURN.apply(p)), plan.transform.apply(p))


def test_registered_walks_go_back_to_the_first_walks_frame_and_onto_the_grid() -> None:
    loop = rectangle_loop(5.0, 3.0)
    second = moved_walk(loop, 90.0, (20.0, 3.0))
    plan = plan_walks([loop, second])
    to_first = registered_to_first(plan, [loop, second])
    assert to_first[1] is not None  # the rectangle fits itself turned by a half turn too: compare shapes
    line = LineString(loop.xy_m)
    assert max(line.distance(Point(q)) for q in to_first[1].apply(second.xy_m)) < 0.1
    assert registered_to_first(plan_walks([loop]), [loop]) == (None,)
    with pytest.raises(InvalidInputError, match="2 walks but 1"):
        registered_to_first(plan, [loop])
    # walks placed in the room (here: the first walk's frame) land where the plan saw them
    room_walks = [FramedWalk(loop), FramedWalk(second, WalkFrame(to_room=to_first[1]))]
    on_grid = walks_on_plan_grid(plan, room_walks)
    assert np.allclose(on_grid[0].xy_m, plan.walks_grid[0].xy_m)
    assert np.median(np.linalg.norm(on_grid[1].xy_m - plan.walks_grid[1].xy_m, axis=1)) < 0.1
