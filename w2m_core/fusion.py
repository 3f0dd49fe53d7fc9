"""Several walks of one room, each in its own frame, fused into one input.

Each walk is aligned to its own dominant axes and centred (:func:`w2m_core.grid.align_walk`); the
walks are then registered to the first one by maximising the normalised cross-correlation of their
rasterised paths (a 1 m cone), over rotations (every 3 degrees of the circle, then 0.5 degrees around
the best) and translations (FFT, refined below a cell by a parabola through the peak). The registered
walks are then moved together so that the bounding box of their union is centred in the grid (one walk
is centred on its own, as :func:`~w2m_core.grid.align_walk` does).

Stacking rule: the fused input is the pixel-wise **maximum** of the registered maps, which is exactly
the inverse-distance map of the union of the walks (the distance to a union is the minimum of the
distances), so a cascade trained on single walks takes it as it is for the footprint and the
furniture. The per-walk registered maps are kept beside it (:attr:`FusedWalks.idms`): the cascade's
door stage reads them one walk at a time and pools the door probabilities
(:class:`w2m_core.cascade.CascadeParams`, ``door_pooling``).

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 7.2 (several walks of one room stacked).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage, signal

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid import align_walk, inverse_distance_map, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import GridTransform, Walk, readonly_array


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
        (1.0 for the first walk, and for every walk when they were not registered).
    idms : (w, n, n) float32, each walk's own inverse-distance map in the common grid frame
        (``idm == idms.max(axis=0)``).
    """

    walks_grid: tuple[Walk, ...]
    transform: GridTransform
    transforms: tuple[GridTransform, ...]
    idm: NDArray[np.float32]
    scores: NDArray[np.float64]
    idms: NDArray[np.float32]

    def __post_init__(self) -> None:
        w = len(self.walks_grid)
        if len(self.transforms) != w or self.scores.shape != (w,):
            raise InvalidInputError(
                f"{w} walks but {len(self.transforms)} transforms and scores of shape {self.scores.shape}"
            )
        if self.idms.ndim != 3 or self.idms.shape != (w, *self.idm.shape):
            raise InvalidInputError(f"idms has shape {self.idms.shape}, expected ({w}, *{self.idm.shape})")
        for name in ("idm", "scores", "idms"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))

    @property
    def n_walks(self) -> int:
        """Number of fused walks."""
        return len(self.walks_grid)


REGISTRATION_CUTOFF_M = 1.0  # a wider, smoother cone than the network input's 0.5 m for registration


def _reg_map(walk_grid: Walk, params: GridParams) -> NDArray[np.float64]:
    wide = GridParams(params.n_cells, params.cell_size_m, REGISTRATION_CUTOFF_M, params.margin_cells)
    return walk_idm(walk_grid, wide).astype(np.float64)


class _TurnedMap:
    """A walk's registration map, rasterised once and resampled for any turn about the grid centre.

    The map is rasterised at twice the grid's resolution (with a border of one cutoff) and sampled
    bilinearly, instead of rasterising the turned walk at every angle; ``benchmarks/eval_registration.py``
    finds the same poses both ways (docs/benchmarks.md).
    """

    def __init__(self, walk_grid: Walk, params: GridParams, factor: int = 2) -> None:
        self.params = params
        self.pad_m = REGISTRATION_CUTOFF_M
        self.fine_m = params.cell_size_m / factor
        n_fine = round((params.size_m + 2 * self.pad_m) / self.fine_m)
        self.map = inverse_distance_map(
            walk_grid.xy_m + self.pad_m, n_fine, self.fine_m, REGISTRATION_CUTOFF_M
        ).astype(np.float64)
        centres = (np.arange(params.n_cells) + 0.5) * params.cell_size_m
        self.x_m, self.y_m = np.meshgrid(centres, centres)

    def turned(self, angle_rad: float) -> NDArray[np.float64]:
        """The map of the walk turned by ``angle_rad`` about the grid centre, on the grid's cells."""
        h = self.params.size_m / 2
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        # a cell centre q of the turned map comes from p = R(-angle) (q - h) + h of the walk's map
        x = c * (self.x_m - h) + s * (self.y_m - h) + h
        y = -s * (self.x_m - h) + c * (self.y_m - h) + h
        rows = (y + self.pad_m) / self.fine_m - 0.5
        cols = (x + self.pad_m) / self.fine_m - 0.5
        out: NDArray[np.float64] = ndimage.map_coordinates(self.map, [rows, cols], order=1, cval=0.0)
        return out


def register_to(ref_walk: Walk, walk_grid: Walk, params: GridParams) -> tuple[GridTransform, float]:
    """The rotation and shift (a grid-frame transform) that best lay a walk on another.

    Both walks are rasterised with a 1 m cone (smoother than the 0.5 m network input) and
    cross-correlated (FFT) for rotations about the grid centre every ``COARSE_STEP_DEG`` of the
    circle, then every ``FINE_STEP_DEG`` around the best one; the shift is refined below a cell by a
    parabola through the correlation peak.

    Returns
    -------
    transform : grid frame of ``walk_grid`` to the grid frame of ``ref_walk``.
    score : the normalised cross-correlation at the optimum, in [0, 1].
    """
    half = params.size_m / 2
    c = params.cell_size_m
    ref = _reg_map(ref_walk, params)
    ref_energy = float((ref**2).sum())

    moving = _TurnedMap(walk_grid, params)

    def at(angle_rad: float) -> tuple[float, GridTransform]:
        turn = GridTransform(angle_rad, (half, half), (half, half))
        idm = moving.turned(angle_rad)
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


def fuse_walks(
    walks: Sequence[Walk], params: GridParams = GridParams(), same_frame: bool = False
) -> FusedWalks:
    """Register walks of one room to the first and fuse their inverse-distance maps.

    Parameters
    ----------
    walks : the room's walks, each in its own frame; the first one sets the frame of the result.
    params : the grid.
    same_frame : the walks already share one frame (recorded against a common map, or simulated in
        the room's frame): skip the registration and move every walk with the first walk's alignment.

    Returns
    -------
    The walks in a common grid frame, their transforms, and the fused and per-walk maps. For one walk
    the result is :func:`~w2m_core.grid.align_walk` and :func:`~w2m_core.grid.walk_idm` of it.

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
        if same_frame:
            grid_walks.append(Walk(w.t_s, tf0.walk_to_grid(w.xy_m)))
            transforms.append(tf0)
            scores.append(1.0)
            continue
        aligned, tf = align_walk(w, params)
        reg, score = register_to(first, aligned, params)
        grid_walks.append(Walk(aligned.t_s, reg.walk_to_grid(aligned.xy_m)))
        transforms.append(reg.compose(tf))
        scores.append(score)
    if len(grid_walks) > 1:
        grid_walks, transforms = _centre_union(grid_walks, transforms, params)
    idms = np.stack([walk_idm(g, params) for g in grid_walks]).astype(np.float32)
    idm = idms.max(axis=0)
    return FusedWalks(tuple(grid_walks), transforms[0], tuple(transforms), idm, np.asarray(scores), idms)


def _centre_union(
    grid_walks: list[Walk], transforms: list[GridTransform], params: GridParams
) -> tuple[list[Walk], list[GridTransform]]:
    """Shift registered walks so that their union's bounding box is centred in the grid.

    Raises
    ------
    WalkTooLargeError
        If the union (plus the grid margin on each side) does not fit the grid.
    """
    pts = np.concatenate([g.xy_m for g in grid_walks])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    usable = params.size_m - 2 * params.margin_cells * params.cell_size_m
    if np.any(hi - lo > usable + 1e-9):
        raise WalkTooLargeError(
            f"the {len(grid_walks)} registered walks together span {hi[0] - lo[0]:.2f} m x "
            f"{hi[1] - lo[1]:.2f} m, but the grid holds at most {usable:.2f} m; are they of one room? "
            "Plan walks of different rooms on their own"
        )
    shift = params.size_m / 2 - (lo + hi) / 2
    move = GridTransform(0.0, (0.0, 0.0), (float(shift[0]), float(shift[1])))
    moved = [Walk(g.t_s, g.xy_m + shift) for g in grid_walks]
    return moved, [move.compose(t) for t in transforms]
