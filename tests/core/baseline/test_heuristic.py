"""Known-answer tests of the non-learned baseline."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from shapely.geometry import LineString, box

from w2m_core.baseline import HeuristicParams, heuristic_plan_grid, visited_cells
from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import door_segments, inverse_distance_map, polygons_to_mask, transform_grid
from w2m_core.metrics import door_precision_recall, mask_iou
from w2m_core.params import GridParams
from w2m_core.types import Cell

GRID = GridParams()
X0, Y0, X1, Y1 = 4.0, 4.0, 8.0, 7.0  # a 4 m x 3 m room
INSET_M = 0.6  # the walk keeps about half a metre off the walls


def loop_walk(x0: float, y0: float, x1: float, y1: float, inset: float, door_x: float) -> NDArray[np.float64]:
    """Enter at a door on the bottom wall, walk once around the room, leave through the same door."""
    a, b, c, d = x0 + inset, y0 + inset, x1 - inset, y1 - inset
    return np.array(
        [[door_x, y0 + 0.05], [door_x, b], [c, b], [c, d], [a, d], [a, b], [door_x, b], [door_x, y0 + 0.05]]
    )


def test_rectangle_loop_footprint_iou() -> None:
    walk = loop_walk(X0, Y0, X1, Y1, INSET_M, door_x=6.0)
    g = heuristic_plan_grid(walk)
    truth = polygons_to_mask(box(X0, Y0, X1, Y1), GRID.n_cells, GRID.cell_size_m)
    assert mask_iou(g.interior, truth) > 0.8
    # On this clean walk the footprint is exact.
    assert np.array_equal(g.interior, truth)


def test_wall_offset_sets_how_far_the_walls_are() -> None:
    truth = polygons_to_mask(box(X0, Y0, X1, Y1), GRID.n_cells, GRID.cell_size_m)
    closer = loop_walk(X0, Y0, X1, Y1, 0.45, door_x=6.0)
    g = heuristic_plan_grid(closer, params=HeuristicParams(wall_offset_m=0.25))
    assert np.array_equal(g.interior, truth)
    # With the default 0.5 m offset the same walk gives a room one cell larger on every side.
    g = heuristic_plan_grid(closer)
    assert g.interior.sum() == (16 + 2) * (12 + 2)
    assert mask_iou(g.interior, truth) == pytest.approx(16 * 12 / (18 * 14))


def test_walk_starting_at_a_door_puts_a_door_there() -> None:
    true_door = LineString([(5.5, Y0), (6.5, Y0)])
    g = heuristic_plan_grid(loop_walk(X0, Y0, X1, Y1, INSET_M, door_x=6.0))
    doors = door_segments(g)
    assert len(doors) == 1
    assert doors[0].distance(true_door) <= 0.25
    assert doors[0].length == pytest.approx(1.0)
    assert door_precision_recall(doors, [true_door]) == (1.0, 1.0)


def test_walk_touching_a_wall_mid_way_puts_a_door_there() -> None:
    walk = loop_walk(X0, Y0, X1, Y1, INSET_M, door_x=6.0)
    c, yd = X1 - INSET_M, 5.5
    detour = np.array([[c, yd], [X1 - 0.1, yd], [c, yd]])
    walk = np.concatenate([walk[:3], detour, walk[3:]])  # along the right wall, out to it and back
    g = heuristic_plan_grid(walk)
    true_doors = [LineString([(5.5, Y0), (6.5, Y0)]), LineString([(X1, yd - 0.5), (X1, yd + 0.5)])]
    assert door_precision_recall(door_segments(g), true_doors) == (1.0, 1.0)


def test_walk_circling_a_block_leaves_furniture_there() -> None:
    block = box(5.75, 5.5, 7.25, 6.5)
    clear = 0.5  # visited cells reach to 0.25 m of the block, furniture_offset_m covers the rest
    a, b, c, d = 5.75 - clear, 5.5 - clear, 7.25 + clear, 6.5 + clear
    walk = np.array([[6.5, 4.05], [6.5, b], [c, b], [c, d], [a, d], [a, b], [6.5, b], [6.5, 4.05]])
    g = heuristic_plan_grid(walk)
    block_mask = polygons_to_mask(block, GRID.n_cells, GRID.cell_size_m)
    assert np.array_equal(g.furniture, block_mask)
    assert np.all(g.interior[block_mask])


def test_wall_pockets_can_be_switched_off() -> None:
    walk = loop_walk(X0, Y0, X1, Y1, INSET_M, door_x=6.0)
    g = heuristic_plan_grid(walk, params=HeuristicParams(wall_pockets_as_furniture=False))
    assert g.furniture.sum() > 0  # the middle of the loop is still an enclosed pocket
    none = heuristic_plan_grid(walk, params=HeuristicParams(furniture_max_fraction=0.0))
    assert none.furniture.sum() == 0


def test_idm_input_matches_polyline_input() -> None:
    walk = loop_walk(X0, Y0, X1, Y1, INSET_M, door_x=6.0)
    idm = inverse_distance_map(walk, GRID.n_cells, GRID.cell_size_m, GRID.idm_cutoff_m)
    a = heuristic_plan_grid(walk)
    b = heuristic_plan_grid(walk, idm=idm)
    assert np.array_equal(a.cells, b.cells)
    assert np.array_equal(a.seg_h, b.seg_h)
    with pytest.raises(InvalidInputError, match="idm has shape"):
        heuristic_plan_grid(walk, idm=idm[:10])
    with pytest.raises(InvalidInputError, match="idm_cutoff_m"):
        heuristic_plan_grid(walk, params=HeuristicParams(visit_radius_m=0.6), idm=idm)


def test_rotating_the_walk_rotates_the_cells() -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(5.0, 11.0, size=(25, 2))
    g = heuristic_plan_grid(pts)
    size = GRID.size_m
    rotated = np.c_[size - pts[:, 1], pts[:, 0]]  # a quarter turn counter-clockwise about the centre
    g_rot = heuristic_plan_grid(rotated)
    assert np.array_equal(g_rot.cells, transform_grid(g, 1).cells)


def test_grid_is_consistent() -> None:
    rng = np.random.default_rng(0)
    g = heuristic_plan_grid(rng.uniform(4.0, 12.0, size=(40, 2)))
    assert g.cells.shape == (64, 64)
    assert set(np.unique(g.cells)) <= {Cell.OUT, Cell.IN, Cell.FURN}
    assert g.interior.any()
    # Doors lie on the boundary (make_grid checks it) and are whole segments: 1 m, or a whole
    # straight run of the boundary when that is shorter.
    for d in door_segments(g):
        assert d.length / 0.25 == pytest.approx(round(d.length / 0.25))
        assert d.length >= 0.25


def test_visited_cells_known_answer() -> None:
    v = visited_cells(np.array([[1.0, 1.0], [1.1, 1.0]]), 8, 0.25, 0.2)
    assert np.argwhere(v).tolist() == [[3, 3], [3, 4], [4, 3], [4, 4]]


@pytest.mark.parametrize(
    ("walk", "match"),
    [
        (np.zeros((0, 2)), "at least two"),
        (np.array([[5.0, 5.0]]), "at least two"),
        (np.zeros((5, 3)), "expected"),
        (np.array([[5.0, 5.0], [np.nan, 5.0]]), "NaN"),
        (np.full((10, 2), 5.0), "shorter than one cell"),
        (np.array([[5.0, 5.0], [5.1, 5.0]]), "shorter than one cell"),
    ],
)
def test_degenerate_input_is_rejected(walk: NDArray[np.float64], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        heuristic_plan_grid(walk)


def test_walk_outside_the_grid_is_rejected() -> None:
    with pytest.raises(WalkTooLargeError, match="align it first"):
        heuristic_plan_grid(np.array([[-1.0, 5.0], [5.0, 5.0]]))


def test_bad_params_are_rejected() -> None:
    with pytest.raises(InvalidInputError, match="visit_radius_m"):
        HeuristicParams(visit_radius_m=0.0)
    with pytest.raises(InvalidInputError, match="furniture_max_fraction"):
        HeuristicParams(furniture_max_fraction=2.0)
