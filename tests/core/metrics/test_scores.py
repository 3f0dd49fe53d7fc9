"""Known-answer tests of the paper's metrics (Walk2Map Sec. 7.1)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shapely.affinity import translate
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from w2m_core.errors import InvalidInputError
from w2m_core.grid import door_segments, footprint_polygon, make_grid, mask_to_polygons, shift_grid
from w2m_core.metrics import (
    RoomScores,
    aggregate_scores,
    cell_precision_recall,
    door_precision_recall,
    f1_from_averages,
    score_grids,
    score_plan_features,
)
from w2m_core.types import Cell, FloorPlanGrid

N = 32
# A 4 m x 3 m room: 16 x 12 cells, rows 4..15, columns 6..21.
ROWS, COLS = slice(4, 16), slice(6, 22)
H, W = 12, 16


def room(door: tuple[int, int, int] | None = (4, 10, 14), furniture: bool = True) -> FloorPlanGrid:
    """The reference room; ``door`` = (row of the horizontal segment, first column, stop column)."""
    cells = np.zeros((N, N), dtype=np.uint8)
    cells[ROWS, COLS] = Cell.IN
    if furniture:
        cells[10:12, 12:15] = Cell.FURN  # 2 x 3 block in the middle
    door_h = None
    if door is not None:
        door_h = np.zeros((N + 1, N), dtype=bool)
        door_h[door[0], door[1] : door[2]] = True
    return make_grid(cells, door_h=door_h)


def assert_scores_equal(a: RoomScores, b: RoomScores) -> None:
    for name, x in a.to_dict().items():
        y = b.to_dict()[name]
        assert (x is None and y is None) or x == pytest.approx(y), name


# ------------------------------------------------------------------------------------------- grids


def test_identical_grids_score_one() -> None:
    g = room()
    s = score_grids(g, g)
    assert s == RoomScores(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)


def test_shift_by_one_cell_is_within_tolerance_but_lowers_iou() -> None:
    g = room()
    s = score_grids(shift_grid(g, 0, 1), g)
    assert s.interior_p == 1.0
    assert s.interior_r == 1.0
    assert s.furniture_p == 1.0
    assert s.furniture_r == 1.0
    assert s.door_p == 1.0  # the door moved 0.25 m along its wall: the lines still touch
    assert s.footprint_iou == pytest.approx(15 * H / (17 * H))


def test_shift_by_three_cells_hand_computed() -> None:
    # True columns 0..15, predicted 3..18. Found true cells: columns 2..15 (14 of 16); correct
    # predicted cells: columns 3..16 (14 of 16). IoU: 13 shared columns of 19.
    g = room(door=None, furniture=False)
    s = score_grids(shift_grid(g, 0, 3), g)
    assert s.interior_p == pytest.approx(14 / 16)
    assert s.interior_r == pytest.approx(14 / 16)
    assert s.footprint_iou == pytest.approx(13 / 19)
    assert math.isnan(s.door_p) and math.isnan(s.door_r)
    assert math.isnan(s.furniture_p) and math.isnan(s.furniture_r)


def test_diagonal_shift_is_outside_the_four_neighbourhood() -> None:
    # Shifted by (1, 1) cell: every true cell has a predicted 4-neighbour except the lower-left corner
    # cell, and every predicted cell a true 4-neighbour except the upper-right one.
    g = room(door=None, furniture=False)
    s = score_grids(shift_grid(g, 1, 1), g)
    assert s.interior_r == pytest.approx(1 - 1 / (H * W))
    assert s.interior_p == pytest.approx(1 - 1 / (H * W))
    assert s.footprint_iou == pytest.approx((H - 1) * (W - 1) / (2 * H * W - (H - 1) * (W - 1)))


def test_cell_precision_recall_counts_each_side() -> None:
    t = np.zeros((6, 6), dtype=bool)
    t[2, 2] = True
    p = np.zeros((6, 6), dtype=bool)
    p[2, 3] = p[4, 4] = True  # one within a cell, one 2.8 cells away
    assert cell_precision_recall(p, t) == (0.5, 1.0)
    assert cell_precision_recall(t, p) == (1.0, 0.5)
    # (4, 4) is sqrt(8) cells = 0.71 m from (2, 2): outside 0.5 m, inside 0.75 m.
    assert cell_precision_recall(p, t, tol_m=0.5) == (0.5, 1.0)
    assert cell_precision_recall(p, t, tol_m=0.75) == (1.0, 1.0)


@pytest.mark.parametrize(
    ("rows_up", "matched"),
    [(0, True), (1, True), (2, False)],
)
def test_door_matched_within_a_quarter_metre(rows_up: int, matched: bool) -> None:
    truth = room()
    pred = shift_grid(truth, rows_up, 0)  # the door moves rows_up * 0.25 m perpendicular to itself
    s = score_grids(pred, truth)
    assert s.door_p == (1.0 if matched else 0.0)
    assert s.door_r == (1.0 if matched else 0.0)


@pytest.mark.parametrize(("start", "matched"), [(14, True), (15, True), (16, False)])
def test_door_along_the_wall(start: int, matched: bool) -> None:
    # True door on segments 10..13 (x in [2.5, 3.5]); a predicted door on segments start..start+3
    # leaves a gap of (start - 14) * 0.25 m along the wall.
    truth = room(door=(4, 10, 14))
    pred = room(door=(4, start, start + 4))
    s = score_grids(pred, truth)
    assert s.door_p == (1.0 if matched else 0.0)
    assert s.door_r == (1.0 if matched else 0.0)


def test_door_gap_of_exactly_a_quarter_metre_matches() -> None:
    t = [LineString([(0.0, 0.0), (1.0, 0.0)])]
    assert door_precision_recall([LineString([(1.25, 0.0), (2.25, 0.0)])], t) == (1.0, 1.0)
    assert door_precision_recall([LineString([(1.5, 0.0), (2.5, 0.0)])], t) == (0.0, 0.0)
    assert door_precision_recall([LineString([(0.0, 0.25), (1.0, 0.25)])], t) == (1.0, 1.0)
    assert door_precision_recall([LineString([(0.0, 0.5), (1.0, 0.5)])], t) == (0.0, 0.0)


def test_door_precision_and_recall_count_each_side() -> None:
    t = [LineString([(0, 0), (1, 0)]), LineString([(5, 0), (6, 0)]), LineString([(9, 0), (10, 0)])]
    p = [LineString([(0, 0.1), (1, 0.1)]), LineString([(0.2, 0), (0.8, 0)]), LineString([(20, 0), (21, 0)])]
    prec, rec = door_precision_recall(p, t)
    assert prec == pytest.approx(2 / 3)
    assert rec == pytest.approx(1 / 3)


def test_no_predicted_door_gives_nan_precision_excluded_from_average() -> None:
    truth = room()
    pred = room(door=None)
    s = score_grids(pred, truth)
    assert math.isnan(s.door_p)
    assert s.door_r == 0.0
    s_true_only = score_grids(room(door=None), room(door=None))
    assert math.isnan(s_true_only.door_p) and math.isnan(s_true_only.door_r)
    perfect = score_grids(truth, truth)
    table = aggregate_scores([s, perfect], "x")
    assert table.doors.precision == 1.0  # only the room with a predicted door
    assert table.doors.n_rooms_precision == 1
    assert table.doors.recall == 0.5
    assert table.doors.n_rooms_recall == 2


def test_empty_prediction() -> None:
    truth = room()
    pred = make_grid(np.zeros((N, N), dtype=np.uint8))
    s = score_grids(pred, truth)
    assert math.isnan(s.interior_p) and s.interior_r == 0.0
    assert math.isnan(s.furniture_p) and s.furniture_r == 0.0
    assert math.isnan(s.door_p) and s.door_r == 0.0
    assert s.footprint_iou == 0.0
    both_empty = score_grids(pred, pred)
    assert all(v is None for v in both_empty.to_dict().values())


def test_grids_of_different_size_are_rejected() -> None:
    with pytest.raises(InvalidInputError, match="same shape"):
        score_grids(make_grid(np.zeros((8, 8), dtype=np.uint8)), room())


# ------------------------------------------------------------------------------------------ tables


def test_aggregate_f1_from_averages_two_rooms() -> None:
    a = RoomScores(1.0, 0.5, math.nan, 0.0, 0.6, math.nan, 0.5)
    b = RoomScores(0.5, 1.0, 1.0, 0.5, 0.2, 0.8, math.nan)
    t = aggregate_scores([a, b], "hand")
    assert t.n_rooms == 2
    # Interior: P = R = 0.75 so F1 = 0.75 (the mean of the per-room F1s would be 2/3).
    assert (t.interior.precision, t.interior.recall, t.interior.f1) == pytest.approx((0.75, 0.75, 0.75))
    assert (t.interior.n_rooms_precision, t.interior.n_rooms_recall) == (2, 2)
    # Doors: P = 1.0 over 1 room, R = 0.25 over 2, F1 = 2 * 0.25 / 1.25 = 0.4.
    assert (t.doors.precision, t.doors.recall, t.doors.f1) == pytest.approx((1.0, 0.25, 0.4))
    assert (t.doors.n_rooms_precision, t.doors.n_rooms_recall) == (1, 2)
    # Furniture: P = 0.4 over 2 rooms, R = 0.8 over 1, F1 = 2 * 0.32 / 1.2.
    assert (t.furniture.precision, t.furniture.recall) == pytest.approx((0.4, 0.8))
    assert t.furniture.f1 == pytest.approx(0.64 / 1.2)
    assert (t.furniture.n_rooms_precision, t.furniture.n_rooms_recall) == (2, 1)
    assert t.footprint_iou == 0.5
    assert t.n_rooms_iou == 1
    assert t.row("doors") is t.doors


def test_table_outputs() -> None:
    a = RoomScores(1.0, 0.5, math.nan, math.nan, 0.6, math.nan, 0.5)
    t = aggregate_scores([a], "heuristic")
    md = t.to_markdown()
    assert "**heuristic** (1 rooms)" in md
    assert "| Interior | 1.000 | 0.500 | 0.667 | 1 / 1 |" in md
    assert "| Doors | n/a | n/a | n/a | 0 / 0 |" in md
    assert "| Footprint IoU | 0.500 |" in md
    d = t.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["rows"][1]["precision"] is None
    assert math.isnan(t.doors.f1)
    with pytest.raises(InvalidInputError):
        t.row("walls")


def test_aggregate_rejects_empty_and_f1_edge_cases() -> None:
    with pytest.raises(InvalidInputError, match="no room"):
        aggregate_scores([], "x")
    assert f1_from_averages(0.0, 0.0) == 0.0
    assert math.isnan(f1_from_averages(math.nan, 1.0))


# ------------------------------------------------------------------------------ geometry features


def features(g: FloorPlanGrid) -> tuple[Polygon, list[LineString], MultiPolygon]:
    return footprint_polygon(g), door_segments(g), mask_to_polygons(g.furniture, g.cell_size_m)


def moved(
    f: tuple[Polygon, list[LineString], MultiPolygon], dx: float, dy: float
) -> tuple[Polygon, list[LineString], MultiPolygon]:
    fp, doors, furn = f
    return translate(fp, dx, dy), [translate(d, dx, dy) for d in doors], translate(furn, dx, dy)


def test_score_plan_features_equals_score_grids() -> None:
    truth = room()
    shifted = shift_grid(truth, 1, 2)
    cells = np.array(shifted.cells)
    cells[13:15, 8:10] = Cell.FURN  # an extra furniture block
    door_v = np.zeros((N, N + 1), dtype=bool)
    door_v[8:12, 8] = True  # a door on the left wall (column 8 after the shift)
    pred = make_grid(cells, door_h=shifted.door_h, door_v=door_v)
    expected = score_grids(pred, truth)
    got = score_plan_features(*features(pred), *features(truth))
    assert_scores_equal(got, expected)
    assert (got.door_p, got.door_r) == (0.5, 1.0)  # the shifted door matches, the new one does not
    # Translating both plans by the same amount changes nothing.
    got_moved = score_plan_features(
        *moved(features(pred), 100.0, -40.0), *moved(features(truth), 100.0, -40.0)
    )
    assert_scores_equal(got_moved, expected)


def test_bbox_centre_alignment_removes_a_translation() -> None:
    truth = features(room())
    pred = moved(truth, 3.1, -2.7)
    aligned = score_plan_features(*pred, *truth, align="bbox_centre")
    assert aligned == RoomScores(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    raw = score_plan_features(*pred, *truth, align="none")
    assert raw.footprint_iou < 0.5
    assert raw.door_p == 0.0


def test_score_plan_features_empty_and_bad_inputs() -> None:
    fp = box(0, 0, 4, 3)
    s = score_plan_features(Polygon(), [], MultiPolygon(), fp, [], MultiPolygon(), align="bbox_centre")
    assert math.isnan(s.interior_p) and s.interior_r == 0.0
    assert math.isnan(s.furniture_p) and math.isnan(s.furniture_r)
    nothing = score_plan_features(Polygon(), [], Polygon(), Polygon(), [], Polygon())
    assert all(v is None for v in nothing.to_dict().values())
    with pytest.raises(InvalidInputError, match="align"):
        score_plan_features(fp, [], Polygon(), fp, [], Polygon(), align="centroid")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="different frames"):
        score_plan_features(translate(fp, 5000.0, 0.0), [], Polygon(), fp, [], Polygon())


def test_non_grid_geometry_is_rasterised_by_cell_centres() -> None:
    # A 1 m x 1 m square offset by 0.1 m covers the same 16 cell centres as the unshifted one.
    s = score_plan_features(box(0.1, 0.1, 1.1, 1.1), [], Polygon(), box(0, 0, 1, 1), [], Polygon())
    assert s.footprint_iou == 1.0


def test_score_plan_of_the_truth_itself_is_perfect_and_a_shift_is_not() -> None:
    from shapely import affinity

    from tests.common import furnished_room
    from w2m_core.metrics import score_plan
    from w2m_core.types import RigidTransform
    from w2m_core.vectorise import grid_to_plan

    g = furnished_room()
    plan = grid_to_plan(g, RigidTransform(), np.zeros((64, 64), np.float32), "truth")
    s = score_plan(plan, g)
    assert (s.interior_p, s.interior_r, s.door_p, s.door_r, s.furniture_p, s.furniture_r) == (
        1,
        1,
        1,
        1,
        1,
        1,
    )
    assert s.footprint_iou == 1.0
    shifted = grid_to_plan(
        g, RigidTransform(0.0, (0.0, 0.0), (0.0, -0.5)), np.zeros((64, 64), np.float32), "x"
    )
    assert shifted.footprint.equals(affinity.translate(plan.footprint, 0.0, 0.5))
    moved = score_plan(shifted, g)
    assert moved.footprint_iou < 1.0 and moved.door_p == 0.0  # the door is 0.5 m off its wall: beyond 0.25 m
    assert score_plan(shifted, g, align="bbox_centre").footprint_iou == 1.0
