import itertools

import numpy as np
import pytest

from tests.common import rectangle_loop
from w2m_core.errors import InvalidInputError
from w2m_core.fusion import fuse_walks
from w2m_core.types import Walk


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
    back = f.transform.grid_to_walk(f.transforms[1].walk_to_grid(moved.xy_m))
    assert np.median(np.linalg.norm(back - w.xy_m, axis=1)) < 0.1
    assert f.scores[1] > 0.95


def test_fused_map_is_the_map_of_the_union() -> None:
    w = rectangle_loop(4.0, 3.0)
    f = fuse_walks([w, w])
    assert np.allclose(f.idm, fuse_walks([w]).idm, atol=0.05)


def test_no_walk_is_an_error() -> None:
    with pytest.raises(InvalidInputError, match="no walk"):
        fuse_walks([])
