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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import cell_centres_m, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import Walk

__all__ = [
    "N_WALK_CHANNELS",
    "WalkChannelParams",
    "fuse_walk_channels",
    "walk_channels",
    "walk_time_channels",
]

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
    (4, n, n) float32 in [0, 1]: :func:`w2m_core.grid.walk_idm` of the walk, then
    :func:`walk_time_channels` (ends, dwell and passes). Samples off the grid add nothing.

    Examples
    --------
    A walker who stands 10 s in one cell and then walks on: that cell's dwell saturates.

    >>> t = np.r_[np.arange(0.0, 10.0, 0.5), 10.0 + np.arange(1, 11) * 0.1]
    >>> x = np.r_[np.full(20, 8.1), 8.1 + np.arange(1, 11) * 0.1]
    >>> maps = walk_channels(Walk(t, np.c_[x, np.full_like(x, 8.1)]))
    >>> float(maps[2, 32, 32]), float(maps[3, 32, 32])
    (1.0, 0.3333333432674408)
    """
    out = np.empty((N_WALK_CHANNELS, grid.n_cells, grid.n_cells), np.float32)
    out[0] = walk_idm(walk_grid, grid)
    out[1:] = walk_time_channels(walk_grid, grid, params)
    return out


def walk_time_channels(
    walk_grid: Walk, grid: GridParams = GridParams(), params: WalkChannelParams = WalkChannelParams()
) -> NDArray[np.float32]:
    """The three maps of :func:`walk_channels` after the inverse distance: ends, dwell, passes.

    Returns
    -------
    (3, n, n) float32 in [0, 1] (for stored walks whose inverse-distance map is already known).
    """
    n = grid.n_cells
    xy = walk_grid.xy_m
    out = np.zeros((N_WALK_CHANNELS - 1, n, n), np.float32)
    centres = cell_centres_m(n, grid.cell_size_m)
    for p in (xy[0], xy[-1]):
        d2 = np.sum((centres - p) ** 2, axis=-1)
        out[0] = np.maximum(out[0], np.exp(-d2 / (2 * params.end_sigma_m**2)).astype(np.float32))
    t = walk_grid.t_s
    share_s = np.zeros_like(t)  # each sample's time: half the gap before and half the gap after
    gaps = np.diff(t)
    share_s[1:] += gaps / 2
    share_s[:-1] += gaps / 2
    cell, on = _cells(xy, grid)
    dwell = np.bincount(cell[on], weights=share_s[on], minlength=n * n)
    out[1] = np.clip(dwell / params.dwell_cap_s, 0.0, 1.0).reshape(n, n)
    entered = on & np.r_[True, cell[1:] != cell[:-1]]  # a sample in another cell than the one before
    passes = np.bincount(cell[entered], minlength=n * n).astype(np.float64)
    out[2] = np.clip(passes / params.passes_cap, 0.0, 1.0).reshape(n, n)
    return out


def fuse_walk_channels(maps: NDArray[np.floating]) -> NDArray[np.float32]:
    """The maps of several registered walks of one room as one: their cell-wise maximum.

    Parameters
    ----------
    maps : (w, 4, n, n) :func:`walk_channels` of each walk, on one grid.

    Returns
    -------
    (4, n, n) float32; the inverse-distance channel is the fused map of the paper's cascade (the
    union of the walks), the others where any walk entered, left, stayed or passed.
    """
    a = np.asarray(maps, dtype=np.float32)
    if a.ndim != 4 or a.shape[0] < 1 or a.shape[1] != N_WALK_CHANNELS:
        raise InvalidInputError(
            f"maps has shape {a.shape}, expected (w, {N_WALK_CHANNELS}, n, n) with w >= 1"
        )
    fused: NDArray[np.float32] = a.max(axis=0)
    return fused


def door_cell_maps(
    door_h: NDArray[np.bool_], door_v: NDArray[np.bool_]
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Segment door masks as two (n, n) cell maps: a cell is 1 if a door segment bounds it.

    Parameters
    ----------
    door_h : (n+1, n) bool.   door_v : (n, n+1) bool.

    Returns
    -------
    h_map, v_map : (n, n) float32; under a quarter turn of the room the two maps swap.
    """
    h = np.asarray(door_h, dtype=bool)
    v = np.asarray(door_v, dtype=bool)
    return (h[:-1] | h[1:]).astype(np.float32), (v[:, :-1] | v[:, 1:]).astype(np.float32)


def furniture_input(
    walk_maps: NDArray[np.floating],
    interior: NDArray[np.bool_],
    door_h: NDArray[np.bool_],
    door_v: NDArray[np.bool_],
) -> NDArray[np.float32]:
    """The furniture stage's input channels (paper Sec. 4.3; cascade v2 adds the walk's other maps).

    Parameters
    ----------
    walk_maps : (n, n) inverse-distance map (the paper's input) or (C, n, n) walk channels
        (:func:`w2m_core.nn.walk_channels`).

    Returns
    -------
    (C + 3, n, n) float32: the walk's maps, interior, horizontal-door cells, vertical-door cells (the
    door maps last: they swap under a quarter turn).
    """
    h_map, v_map = door_cell_maps(door_h, door_v)
    maps = np.asarray(walk_maps, np.float32)
    maps = maps[None] if maps.ndim == 2 else maps
    return np.concatenate([maps, np.stack([np.asarray(interior, np.float32), h_map, v_map])])


def room_walk_maps(
    idm: NDArray[np.floating], walks_grid: Sequence[Walk], grid: GridParams
) -> NDArray[np.float32]:
    """The (4, n, n) walk channels of a room: its (fused) ``idm``, then the walks' ends, dwell, passes fused.

    ``walks_grid``: the room's registered walks in the grid frame; ``idm`` their fused map
    (:attr:`w2m_core.types.PreparedRoom.idm`). See :func:`w2m_core.nn.walk_channels`.
    """
    times = np.max([walk_time_channels(w, grid) for w in walks_grid], axis=0)  # the fusion of the maps
    return np.concatenate([np.asarray(idm, np.float32)[None], times]).astype(np.float32)
