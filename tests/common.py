"""Named canonical cases shared by many tests (as in shapely's tests/common.py)."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from w2m_core.grid import make_grid
from w2m_core.types import Cell, FloorPlanGrid, Walk

N = 64
C = 0.25


def straight_walk(length_m: float = 20.0, speed_mps: float = 1.0, rate_hz: float = 10.0) -> Walk:
    """A straight walk along +x, starting at the origin."""
    t = np.arange(0.0, length_m / speed_mps + 1e-9, 1.0 / rate_hz)
    return Walk(t, np.c_[t * speed_mps, np.zeros_like(t)])


def rectangle_loop(w_m: float = 4.0, h_m: float = 3.0, step_m: float = 0.05) -> Walk:
    """A closed counter-clockwise loop around a w x h rectangle with its corner at the origin."""
    corners = np.array([[0, 0], [w_m, 0], [w_m, h_m], [0, h_m], [0, 0]], dtype=float)
    pts = [corners[0]]
    for a, b in itertools.pairwise(corners):
        k = int(np.ceil(np.linalg.norm(b - a) / step_m))
        pts.extend(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
    xy = np.asarray(pts)
    return Walk(np.arange(len(xy)) * 0.05, xy)


def rect_cells(i0: int, i1: int, j0: int, j1: int, n: int = N) -> NDArray[np.uint8]:
    """Cells with rows i0..i1-1 and columns j0..j1-1 inside."""
    c = np.zeros((n, n), dtype=np.uint8)
    c[i0:i1, j0:j1] = Cell.IN
    return c


def l_room(n: int = N) -> FloorPlanGrid:
    """An L-shaped room: a 5 x 3 m block plus a 2 x 2 m arm above its left end; no doors."""
    c = rect_cells(20, 32, 20, 40, n)
    c[32:40, 20:28] = Cell.IN
    return make_grid(c)


def u_room(n: int = N) -> FloorPlanGrid:
    """A U-shaped room: a 6 x 2 m base and two 2 x 3 m arms."""
    c = rect_cells(20, 28, 20, 44, n)
    c[28:40, 20:28] = Cell.IN
    c[28:40, 36:44] = Cell.IN
    return make_grid(c)


def furnished_room(n: int = N) -> FloorPlanGrid:
    """A 4 x 3 m room (rows 24..35, cols 24..39) with a 1 x 1 m block and a 1 m door in its bottom wall."""
    c = rect_cells(24, 36, 24, 40, n)
    c[28:32, 30:34] = Cell.FURN
    door_h = np.zeros((n + 1, n), dtype=bool)
    door_h[24, 26:30] = True
    return make_grid(c, door_h=door_h)


def walk_with_nan() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arrays of a walk whose third sample is NaN."""
    t = np.arange(5, dtype=float)
    xy = np.c_[t, t]
    xy[2, 0] = np.nan
    return t, xy


def unsorted_time() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arrays of a walk whose time goes backwards at sample 3."""
    t = np.array([0.0, 1.0, 2.0, 1.5, 3.0])
    return t, np.c_[t, t]


def mutate_lines(lines: list[bytes], edits: list[tuple[int, int, str, bytes]]) -> list[bytes]:
    """Apply fuzzing edits to the lines of a file: (line, position, delete|insert|truncate|duplicate, bytes)."""
    lines = list(lines)
    for k, pos, op, chunk in edits:
        k %= len(lines)
        ln = lines[k]
        pos = min(pos, len(ln))
        if op == "delete":
            lines[k] = ln[:pos] + ln[pos + 1 :]
        elif op == "insert":
            lines[k] = ln[:pos] + chunk + ln[pos:]
        elif op == "truncate":
            lines[k] = ln[:pos]
        else:
            lines.insert(k, ln)
    return lines


def line_edits(
    n_lines: int, max_pos: int, tokens: list[bytes], max_edits: int = 6
) -> st.SearchStrategy[list[tuple[int, int, str, bytes]]]:
    """Hypothesis strategy of fuzzing edits for :func:`mutate_lines`: up to ``max_edits`` of
    (line < n_lines, position <= max_pos, operation, a few random bytes or one of ``tokens``)."""
    return st.lists(
        st.tuples(
            st.integers(0, n_lines - 1),
            st.integers(0, max_pos),
            st.sampled_from(["delete", "insert", "truncate", "duplicate"]),
            st.binary(min_size=1, max_size=4) | st.sampled_from(tokens),
        ),
        max_size=max_edits,
    )


IMU_SERIES = (
    "accelerometer",
    "gyroscope",
    "magnetometer",
    "rotation_vector",
    "accelerometer_uncalibrated",
    "gyroscope_uncalibrated",
    "magnetometer_uncalibrated",
)
"""The sensor series of an :class:`~w2m_core.recordings.ImuLog`, by attribute name."""
