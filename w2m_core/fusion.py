"""Several walks of one room, each in its own frame, fused into one input.

Each walk is aligned to its own dominant axes and centred (:func:`w2m_core.grid.align_walk`); the
walks are then registered to the first one by maximising the normalised cross-correlation of their
rasterised paths (a 1 m cone), over rotations (every 3 degrees of the circle, then 0.5 degrees around
the best) and translations (FFT, refined below a cell by a parabola through the peak). The fused input is the pixel-wise **maximum** of the registered maps,
which is exactly the inverse-distance map of the union of the walks (the distance to a union is the
minimum of the distances), so a cascade trained on single walks takes it as it is.

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 7.2 (several walks of one room stacked).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import align_walk, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import GridTransform, Walk


@dataclass(frozen=True, slots=True, eq=False)
class FusedWalks:
    """Walks registered into the first walk's grid frame.

    Attributes
    ----------
    walks_grid : every walk in the common grid frame.
    transform : the first walk's frame to the common grid frame (results go back through it).
    transforms : each walk's own frame to the common grid frame.
    idm : (n, n) float32, the fused inverse-distance map (maximum over the walks).
    scores : (w,) normalised correlation of each walk with the first one at the chosen registration
        (1.0 for the first walk).
    """

    walks_grid: tuple[Walk, ...]
    transform: GridTransform
    transforms: tuple[GridTransform, ...]
    idm: NDArray[np.float32]
    scores: NDArray[np.float64]


REGISTRATION_CUTOFF_M = 1.0  # a wider, smoother cone than the network input's 0.5 m for registration


def _reg_map(walk_grid: Walk, params: GridParams) -> NDArray[np.float64]:
    wide = GridParams(params.n_cells, params.cell_size_m, REGISTRATION_CUTOFF_M, params.margin_cells)
    return walk_idm(walk_grid, wide).astype(np.float64)


def register_to(ref_walk: Walk, walk_grid: Walk, params: GridParams) -> tuple[GridTransform, float]:
    """The quarter turn and whole-cell shift (a grid-frame transform) that best lays a walk on another.

    Both walks are rasterised with a 1 m cone (smoother than the 0.5 m network input) and
    cross-correlated for each quarter turn.

    Returns
    -------
    transform : grid frame of the walk to the grid frame of ``ref_idm``.
    score : the normalised cross-correlation at the optimum, in [0, 1].
    """
    half = params.size_m / 2
    c = params.cell_size_m
    ref = _reg_map(ref_walk, params)
    ref_energy = float((ref**2).sum())

    def at(angle_rad: float) -> tuple[float, GridTransform]:
        turn = GridTransform(angle_rad, (half, half), (half, half))
        idm = _reg_map(Walk(walk_grid.t_s, turn.walk_to_grid(walk_grid.xy_m)), params)
        corr = signal.fftconvolve(ref, idm[::-1, ::-1], mode="full")
        i, j = np.unravel_index(int(np.argmax(corr)), corr.shape)
        norm = np.sqrt(ref_energy * float((idm**2).sum()))
        score = float(corr[i, j] / norm) if norm > 0 else 0.0
        di = i - (idm.shape[0] - 1) + _subcell(corr[max(i - 1, 0) : i + 2, j])
        dj = j - (idm.shape[1] - 1) + _subcell(corr[i, max(j - 1, 0) : j + 2])
        return score, GridTransform(0.0, (0.0, 0.0), (dj * c, di * c)).compose(turn)

    # Coarse search over the whole circle (an axis estimate can be off on a short or diagonal walk),
    # then a finer one around the best angle.
    coarse = np.deg2rad(np.arange(0.0, 360.0, COARSE_STEP_DEG))
    scores = [at(a) for a in coarse]
    k = int(np.argmax([sc for sc, _ in scores]))
    fine = coarse[k] + np.deg2rad(np.arange(-COARSE_STEP_DEG, COARSE_STEP_DEG + 1e-9, FINE_STEP_DEG))
    best = max((at(a) for a in fine), key=lambda r: r[0])
    best = max(best, scores[k], key=lambda r: r[0])
    return best[1], best[0]


COARSE_STEP_DEG = 3.0
FINE_STEP_DEG = 0.5


def _subcell(v: NDArray[np.float64]) -> float:
    """Offset of a peak from its middle sample by a parabola through three samples (0 at the border)."""
    if v.shape[0] != 3:
        return 0.0
    den = v[0] - 2 * v[1] + v[2]
    return float(np.clip(0.5 * (v[0] - v[2]) / den, -0.5, 0.5)) if den < 0 else 0.0


def fuse_walks(walks: Sequence[Walk], params: GridParams = GridParams()) -> FusedWalks:
    """Register walks of one room to the first and fuse their inverse-distance maps.

    Raises
    ------
    InvalidInputError
        If no walk is given.
    WalkTooLargeError
        If a walk, or the registered walks together, do not fit the grid.
    """
    if not walks:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    first, tf0 = align_walk(walks[0], params)
    grid_walks, transforms, scores = [first], [tf0], [1.0]
    for w in walks[1:]:
        aligned, tf = align_walk(w, params)
        reg, score = register_to(first, aligned, params)
        grid_walks.append(Walk(aligned.t_s, reg.walk_to_grid(aligned.xy_m)))
        transforms.append(reg.compose(tf))
        scores.append(score)
    pts = np.concatenate([g.xy_m for g in grid_walks])
    margin = params.margin_cells * params.cell_size_m
    if pts.min() < margin - 1e-9 or pts.max() > params.size_m - margin + 1e-9:
        raise WalkTooLargeError(
            f"the {len(walks)} registered walks together span {np.ptp(pts[:, 0]):.2f} m x "
            f"{np.ptp(pts[:, 1]):.2f} m and leave the {params.size_m:.0f} m grid; are they of one room?"
        )
    idm = np.max(np.stack([walk_idm(g, params) for g in grid_walks]), axis=0).astype(np.float32)
    return FusedWalks(tuple(grid_walks), tf0, tuple(transforms), idm, np.asarray(scores))
