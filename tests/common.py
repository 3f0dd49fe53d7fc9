"""Named canonical cases shared by many tests (as in shapely's tests/common.py).

The walks and rooms live in :mod:`w2m_core.testing` (public) and are re-exported here beside the
fuzzing strategies, which need hypothesis.
"""

from __future__ import annotations

from hypothesis import strategies as st

from w2m_core.testing import C as C
from w2m_core.testing import N as N
from w2m_core.testing import furnished_room as furnished_room
from w2m_core.testing import l_room as l_room
from w2m_core.testing import moved_walk as moved_walk
from w2m_core.testing import rect_cells as rect_cells
from w2m_core.testing import rectangle_loop as rectangle_loop
from w2m_core.testing import straight_walk as straight_walk
from w2m_core.testing import u_room as u_room
from w2m_core.testing import unsorted_time as unsorted_time
from w2m_core.testing import walk_with_nan as walk_with_nan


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
