"""The trivial rules: known answers on hand-made walks in the grid frame."""

from __future__ import annotations

import numpy as np
import pytest

from w2m_core.baseline import dilated_walk_method, unvisited_furniture_method, walk_box_method
from w2m_core.errors import InvalidInputError
from w2m_core.grid import walk_idm
from w2m_core.params import GridParams
from w2m_core.types import PreparedRoom, RigidTransform, Walk

GRID = GridParams()


def _room(xy: np.ndarray) -> PreparedRoom:
    walk = Walk(np.arange(len(xy)) * 0.1, xy)
    return PreparedRoom(walk, RigidTransform(), walk_idm(walk, GRID))


def _line(x0: float, x1: float, y: float) -> np.ndarray:
    x = np.linspace(x0, x1, 81)
    return np.c_[x, np.full_like(x, y)]


def test_the_box_rule_is_the_walks_bounding_box_grown_by_its_margin() -> None:
    """A walk from x = 4 to 12 m at y = 8 m: cell centres within [3.6, 12.4] x [7.6, 8.4] are inside."""
    ((grid, conf),) = walk_box_method(0.4)([_room(_line(4.0, 12.0, 8.0))], GRID)
    rows, cols = np.nonzero(grid.interior)
    # centres 3.625 .. 12.375 (columns 14..49) by 7.625 .. 8.375 (rows 30..33)
    assert conf is None and grid.interior.sum() == 36 * 4
    assert (cols.min(), cols.max()) == (14, 49) and (rows.min(), rows.max()) == (30, 33)
    assert not grid.door_h.any() and not grid.door_v.any() and not grid.furniture.any()


def test_the_walk_rule_puts_a_door_through_each_end_of_the_walk() -> None:
    """An L-shaped walk: from (4, 4) right to (10, 4), then up to (10, 10); each end meets a wall."""
    xy = np.concatenate([_line(4.0, 10.0, 4.0), _line(4.0, 10.0, 10.0)[:, ::-1][1:]])
    ((grid, _),) = dilated_walk_method(0.5)([_room(xy)], GRID)
    assert grid.interior.any() and not grid.furniture.any()
    # two doors of 4 segments (1 m): one on the wall beyond (4, 4), one beyond (10, 10)
    assert grid.door_h.sum() + grid.door_v.sum() == 8
    c = GRID.cell_size_m
    door_x = (np.nonzero(grid.door_v)[1] * c).tolist() + (np.nonzero(grid.door_h)[1] * c + c / 2).tolist()
    door_y = (np.nonzero(grid.door_v)[0] * c + c / 2).tolist() + (np.nonzero(grid.door_h)[0] * c).tolist()
    near = [
        min(np.hypot(np.array(door_x) - px, np.array(door_y) - py)) for px, py in ((4.0, 4.0), (10.0, 10.0))
    ]
    assert max(near) < 1.0


def test_unvisited_furniture_is_the_interior_the_walk_did_not_come_near() -> None:
    """The box around a straight walk grown by 1 m: the rows more than 0.5 m from the walk are furniture."""
    ((grid, _),) = unvisited_furniture_method(walk_box_method(1.0), 0.5)([_room(_line(4.0, 12.0, 8.0))], GRID)
    # the box: cell centres 3.125 .. 12.875 by 7.125 .. 8.875; a centre is visited within 0.5 m of the
    # segment from (4, 8) to (12, 8)
    c = (np.arange(64) + 0.5) * 0.25
    x, y = np.meshgrid(c, c)
    dist = np.hypot(x - np.clip(x, 4.0, 12.0), y - 8.0)
    box = (x > 3.0) & (x < 13.0) & (y > 7.0) & (y < 9.0)
    assert np.array_equal(grid.interior, box)
    assert np.array_equal(grid.furniture, box & (dist >= 0.5))
    assert np.nonzero(grid.furniture[:, 32])[0].tolist() == [28, 29, 34, 35]  # mid-walk: 0.5 m either side


def test_rules_check_their_parameters() -> None:
    with pytest.raises(InvalidInputError, match="margin_m"):
        walk_box_method(-1.0)
    with pytest.raises(InvalidInputError, match="radius_m"):
        dilated_walk_method(0.0)
    with pytest.raises(InvalidInputError, match="visit_radius_m"):
        unvisited_furniture_method(walk_box_method(), 0.0)


def test_the_rules_read_each_walk_on_its_own() -> None:
    """Two short walks 4 m apart: the cells between the end of one and the start of the other are not
    visited (the walks are not joined into one path)."""
    a, b = (
        Walk(np.arange(41) * 0.1, _line(4.0, 6.0, 8.0)[::2]),
        Walk(np.arange(41) * 0.1, _line(10.0, 12.0, 8.0)[::2]),
    )
    idm = np.maximum(walk_idm(a, GRID), walk_idm(b, GRID))
    room = PreparedRoom(
        a,
        RigidTransform(),
        idm,
        walks_grid=(a, b),
        walk_idms=np.stack([walk_idm(a, GRID), walk_idm(b, GRID)]),
    )
    ((grid, _),) = unvisited_furniture_method(walk_box_method(0.4), 0.5)([room], GRID)
    mid = grid.cells[32, 29:35]  # x = 7.25 .. 8.75 m, between the walks, inside the box
    assert np.all(mid == 2)  # furniture: nobody walked there
