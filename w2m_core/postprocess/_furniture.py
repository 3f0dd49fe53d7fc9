"""Furniture post-processing: drop isolated furniture cells (paper Sec. 6).

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 6, "Postprocessing of raw predictions".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError


def drop_isolated_furniture(furn: NDArray[np.bool_], interior: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Clear furniture outside the interior, then furniture cells with no 4-neighbour furniture cell.

    Furniture outside the interior is cleared first, so a cell whose only furniture neighbour lay
    outside becomes isolated and is dropped too. A dropped cell is meant to become IN (paper Sec. 6).

    Parameters
    ----------
    furn : (h, w) bool, predicted furniture cells.
    interior : (h, w) bool, the interior (footprint) map.

    Returns
    -------
    (h, w) bool, the cleaned furniture mask, a subset of ``furn & interior``.

    Examples
    --------
    >>> import numpy as np
    >>> furn = np.array([[1, 1, 0, 1], [0, 0, 0, 0], [1, 0, 0, 0]], dtype=bool)
    >>> drop_isolated_furniture(furn, np.ones((3, 4), bool)).astype(int).tolist()
    [[1, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]
    """
    f = np.asarray(furn)
    inside = np.asarray(interior)
    if f.ndim != 2 or f.shape != inside.shape:
        raise InvalidInputError(
            f"furn has shape {f.shape} and interior {inside.shape}; expected the same (h, w)"
        )
    f = f.astype(bool) & inside.astype(bool)
    p = np.pad(f, 1)
    has_neighbour = p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
    return np.asarray(f & has_neighbour)
