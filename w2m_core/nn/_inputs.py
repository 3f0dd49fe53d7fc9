"""What a walk tells beyond its inverse-distance map: its ends, where it stayed, how often it passed.

The paper's networks read one map per walk, the inverse-distance map I^walk (Sec. 3.2), which has no
time: it cannot say where the walker came in, where they stood still, or which stretch they walked
twice. :func:`walk_channels` adds three maps on the same grid:

- *ends*: a Gaussian bump of ``end_sigma_m`` at the walk's first and last sample (their maximum). People
  enter and leave a room through its doors, so the ends lie on or just inside a door;
- *dwell*: the seconds the walk spent in each cell (each sample's share of time, half the gaps to its
  neighbours), divided by ``dwell_cap_s`` and clipped to 1: where the walker stopped (at furniture
  they used, at a door they opened);
- *passes*: how many separate times the walk entered each cell, divided by ``passes_cap`` and clipped
  to 1: corridors and doorways are passed again and again, the edges of open floor once.

Every map is in [0, 1], float32, (n, n), cell ``[i, j]`` for row i (y) and column j (x), the layout of
:func:`w2m_core.grid.inverse_distance_map`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import cell_centres_m, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import Walk

__all__ = ["N_WALK_CHANNELS", "WalkChannelParams", "walk_channels"]

N_WALK_CHANNELS = 4
"""Maps of :func:`walk_channels`: inverse distance, ends, dwell, passes."""


@dataclass(frozen=True, slots=True)
class WalkChannelParams:
    """The walk's extra input maps (:func:`walk_channels`).

    Attributes
    ----------
    end_sigma_m : standard deviation of the bump at each end of the walk, metres.
    dwell_cap_s : seconds in one cell at which the dwell map saturates.
    passes_cap : entries into one cell at which the passes map saturates.
    """

    end_sigma_m: float = 0.25
    dwell_cap_s: float = 5.0
    passes_cap: int = 3

    def __post_init__(self) -> None:
        if not (self.end_sigma_m > 0 and self.dwell_cap_s > 0 and self.passes_cap >= 1):
            raise InvalidInputError(
                f"end_sigma_m={self.end_sigma_m}, dwell_cap_s={self.dwell_cap_s} must be > 0 and "
                f"passes_cap={self.passes_cap} >= 1"
            )


def _cells(xy_m: NDArray[np.float64], grid: GridParams) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """Flat cell index of each sample, and which samples lie on the grid."""
    ij = np.floor(xy_m[:, ::-1] / grid.cell_size_m).astype(np.intp)  # (row, column)
    on = np.all((ij >= 0) & (ij < grid.n_cells), axis=1)
    return ij[:, 0] * grid.n_cells + ij[:, 1], on


def walk_channels(
    walk_grid: Walk, grid: GridParams = GridParams(), params: WalkChannelParams = WalkChannelParams()
) -> NDArray[np.float32]:
    """The walk's maps on the grid: inverse distance, ends, dwell, passes (module docstring).

    Parameters
    ----------
    walk_grid : the walk in the grid frame (metres, :func:`w2m_core.grid.align_walk`).
    grid : the grid.
    params : the maps' scales.

    Returns
    -------
    (4, n, n) float32 in [0, 1]: :func:`w2m_core.grid.walk_idm` of the walk, then ends, dwell and
    passes. Samples off the grid add nothing.

    Examples
    --------
    A walker who stands 10 s in one cell and then walks on: that cell's dwell saturates.

    >>> t = np.r_[np.arange(0.0, 10.0, 0.5), 10.0 + np.arange(1, 11) * 0.1]
    >>> x = np.r_[np.full(20, 8.1), 8.1 + np.arange(1, 11) * 0.1]
    >>> maps = walk_channels(Walk(t, np.c_[x, np.full_like(x, 8.1)]))
    >>> float(maps[2, 32, 32]), float(maps[3, 32, 32])
    (1.0, 0.3333333432674408)
    """
    n = grid.n_cells
    xy = walk_grid.xy_m
    out = np.zeros((N_WALK_CHANNELS, n, n), np.float32)
    out[0] = walk_idm(walk_grid, grid)
    centres = cell_centres_m(n, grid.cell_size_m)
    for p in (xy[0], xy[-1]):
        d2 = np.sum((centres - p) ** 2, axis=-1)
        out[1] = np.maximum(out[1], np.exp(-d2 / (2 * params.end_sigma_m**2)).astype(np.float32))
    t = walk_grid.t_s
    share_s = np.zeros_like(t)  # each sample's time: half the gap before and half the gap after
    gaps = np.diff(t)
    share_s[1:] += gaps / 2
    share_s[:-1] += gaps / 2
    cell, on = _cells(xy, grid)
    dwell = np.bincount(cell[on], weights=share_s[on], minlength=n * n)
    out[2] = np.clip(dwell / params.dwell_cap_s, 0.0, 1.0).reshape(n, n)
    entered = on & np.r_[True, cell[1:] != cell[:-1]]  # a sample in another cell than the one before
    passes = np.bincount(cell[entered], minlength=n * n).astype(np.float64)
    out[3] = np.clip(passes / params.passes_cap, 0.0, 1.0).reshape(n, n)
    return out
