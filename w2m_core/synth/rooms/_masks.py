"""Boolean footprint masks: runs of cells, padding and cropping, the checks of a valid single room."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.grid import FOUR_CONNECTED
from w2m_core.synth.rooms._params import BoolArray, IntArray

__all__ = ["room_mask_is_valid", "shortest_side_cells"]


def runs(a: BoolArray) -> tuple[IntArray, IntArray, IntArray]:
    """Maximal runs of True along axis 1 of a 2-D mask: (row, start, stop), stop exclusive."""
    pad = np.zeros((a.shape[0], a.shape[1] + 2), dtype=np.int8)
    pad[:, 1:-1] = a
    d = np.diff(pad, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, stops = np.nonzero(d == -1)
    return rows.astype(np.int64), starts.astype(np.int64), stops.astype(np.int64)


def pad1(mask: NDArray[np.bool_]) -> BoolArray:
    """The mask with one row / column of False all around."""
    m = np.asarray(mask, dtype=bool)
    out = np.zeros((m.shape[0] + 2, m.shape[1] + 2), dtype=bool)
    out[1:-1, 1:-1] = m
    return out


def shortest_side_cells(mask: NDArray[np.bool_]) -> int:
    """The shortest wall side or row / column run of a footprint mask, in cells.

    A wall side is a maximal straight run of boundary segments with the interior on the same side
    (an edge of the footprint polygon); a run is a maximal run of interior cells in one row or column.

    Parameters
    ----------
    mask : (h, w) bool, the interior cells.

    Returns
    -------
    int, 0 for an empty mask.

    Examples
    --------
    >>> import numpy as np
    >>> m = np.ones((6, 8), bool); m[3:, 4:] = False     # an L: arms 3 and 4 cells thick
    >>> shortest_side_cells(m)
    3
    """
    p = pad1(mask)
    if not p.any():
        return 0
    lengths = []
    for b in (p, p.T, p[1:] & ~p[:-1], p[:-1] & ~p[1:], (p[:, 1:] & ~p[:, :-1]).T, (p[:, :-1] & ~p[:, 1:]).T):
        _, s, e = runs(b)
        if s.size:
            lengths.append(int((e - s).min()))
    return min(lengths)


def room_mask_is_valid(mask: NDArray[np.bool_], min_side_cells: int = 4) -> bool:
    """Whether a mask is a valid single-room footprint.

    Valid means: non-empty, one 4-connected component, no holes, no two cells touching only at a
    corner across outside cells (the outline is a simple polygon) and every wall side and row /
    column run at least ``min_side_cells`` long.

    Parameters
    ----------
    mask : (h, w) bool, the interior cells.
    min_side_cells : shortest allowed side, cells.

    Examples
    --------
    >>> import numpy as np
    >>> room_mask_is_valid(np.ones((4, 5), bool)), room_mask_is_valid(np.ones((3, 5), bool))
    (True, False)
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2 or not m.any():
        return False
    _, n = ndimage.label(m, structure=FOUR_CONNECTED)
    if n != 1:
        return False
    p = pad1(m)
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    if np.any((a & d & ~b & ~c) | (b & c & ~a & ~d)):
        return False
    if not np.array_equal(ndimage.binary_fill_holes(m, structure=FOUR_CONNECTED), m):
        return False
    return shortest_side_cells(m) >= min_side_cells


def crop(mask: BoolArray) -> BoolArray:
    """The mask cut to the bounding box of its True cells (which must exist)."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
