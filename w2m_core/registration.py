"""Registration of one walk onto another: the rotation and shift that lay their paths on each other.

Both walks are rasterised with a 1 m cone (:data:`REGISTRATION_CUTOFF_M`, smoother than the 0.5 m
network input), optionally with a bump at each walk's entry and exit (:data:`END_WEIGHT`: people enter
and leave a room through its doors), and cross-correlated (FFT) over rotations; each placement has a
margin over the next distinct one, so that an ambiguous fit can be left out
(:func:`w2m_core.fusion.fuse_walks`). Measured in docs/benchmarks.md (``benchmarks/eval_fusion.py``,
``benchmarks/eval_registration.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.grid import inverse_distance_map, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import RigidTransform, Walk

__all__ = [
    "AMBIGUITY_ANGLE_DEG",
    "COARSE_STEP_DEG",
    "END_SIGMA_M",
    "END_WEIGHT",
    "FINE_STEP_DEG",
    "REGISTRATION_CUTOFF_M",
    "SAME_PLACEMENT_NCC",
    "Registration",
    "register_candidates",
    "register_to",
]


REGISTRATION_CUTOFF_M = 1.0  # a wider, smoother cone than the network input's 0.5 m for registration


END_SIGMA_M = 0.3
"""Standard deviation of the bump at each end of a walk in the registration map (``end_weight``)."""

END_WEIGHT = 1.0
"""Weight of the walks' ends in the registration map (:func:`register_candidates`): people enter and
leave a room through its doors, so two walks' entries and exits meet there. 1.0, chosen on validation
rooms whose walk ends vary as in ``data/v2`` (0, 1 and 2 tried; docs/benchmarks.md, which also measures
what it costs when every walk starts and ends away from the doors); 0: the walks' shapes alone."""


def _end_bumps(
    xy_m: NDArray[np.float64], x_m: NDArray[np.float64], y_m: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The larger of two Gaussian bumps (``END_SIGMA_M``) at a walk's first and last point, on points (x, y)."""
    out = np.zeros(x_m.shape)
    for px, py in (xy_m[0], xy_m[-1]):
        out = np.maximum(out, np.exp(-((x_m - px) ** 2 + (y_m - py) ** 2) / (2 * END_SIGMA_M**2)))
    return out


def _reg_map(walk_grid: Walk, params: GridParams, end_weight: float = 0.0) -> NDArray[np.float64]:
    wide = GridParams(params.n_cells, params.cell_size_m, REGISTRATION_CUTOFF_M, params.margin_cells)
    out = walk_idm(walk_grid, wide).astype(np.float64)
    if end_weight > 0:
        centres = (np.arange(params.n_cells) + 0.5) * params.cell_size_m
        x_m, y_m = np.meshgrid(centres, centres)
        out = out + end_weight * _end_bumps(walk_grid.xy_m, x_m, y_m)
    return out


class _TurnedMap:
    """A walk's registration map, rasterised once and resampled for any turn about the grid centre.

    The map is rasterised at twice the grid's resolution (with a border of one cutoff) and sampled
    bilinearly, instead of rasterising the turned walk at every angle; ``benchmarks/eval_registration.py``
    finds the same poses both ways (docs/benchmarks.md).
    """

    def __init__(self, walk_grid: Walk, params: GridParams, factor: int = 2, end_weight: float = 0.0) -> None:
        self.params = params
        self.pad_m = REGISTRATION_CUTOFF_M
        self.fine_m = params.cell_size_m / factor
        n_fine = round((params.size_m + 2 * self.pad_m) / self.fine_m)
        self.map = inverse_distance_map(
            walk_grid.xy_m + self.pad_m, n_fine, self.fine_m, REGISTRATION_CUTOFF_M
        ).astype(np.float64)
        if end_weight > 0:
            fine = (np.arange(n_fine) + 0.5) * self.fine_m - self.pad_m
            fx, fy = np.meshgrid(fine, fine)
            self.map += end_weight * _end_bumps(walk_grid.xy_m, fx, fy)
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


@dataclass(frozen=True, slots=True)
class Registration:
    """Where a walk fits best on another, and how sure that is.

    Attributes
    ----------
    transform : grid frame of the moving walk to the grid frame of the reference walk.
    score : the normalised cross-correlation of the two registration maps at ``transform``, in [0, 1].
    margin : ``score`` minus the best score of a *different* placement: a pose turned by more than
        ``AMBIGUITY_ANGLE_DEG`` that puts the walk's map elsewhere (its correlation with the map at
        ``transform`` under ``SAME_PLACEMENT_NCC``). A symmetric room lets a walk fit turned by 180
        degrees almost as well, and a short walk fits in many places; the margin is then near 0. A
        pose that only relabels a symmetric walk (a rectangular loop turned by 180 degrees lies on
        itself) is the same placement and does not count. ``inf`` when there is no other placement.
    """

    transform: RigidTransform
    score: float
    margin: float


AMBIGUITY_ANGLE_DEG = 30.0
SAME_PLACEMENT_NCC = 0.9
_MAX_ALTERNATIVES = 6


def register_to(
    ref_walk: Walk,
    walk_grid: Walk,
    params: GridParams,
    turn_window_rad: tuple[float, float] | None = None,
    shift_window_m: tuple[tuple[float, float], float] | None = None,
    end_weight: float = END_WEIGHT,
) -> Registration:
    """The rotation and shift (a grid-frame transform) that best lay a walk on another.

    The best of :func:`register_candidates` (``turn_window_rad`` and ``shift_window_m`` as there); its
    margin is its score minus the score of the next distinct placement (``inf`` when there is none).

    Returns
    -------
    The registration: transform from the grid frame of ``walk_grid`` to the grid frame of
    ``ref_walk``, its score and its margin.
    """
    return register_candidates(
        ref_walk,
        walk_grid,
        params,
        turn_window_rad=turn_window_rad,
        shift_window_m=shift_window_m,
        end_weight=end_weight,
    )[0]


def register_candidates(
    ref_walk: Walk,
    walk_grid: Walk,
    params: GridParams,
    n_candidates: int = 3,
    turn_window_rad: tuple[float, float] | None = None,
    shift_window_m: tuple[tuple[float, float], float] | None = None,
    end_weight: float = END_WEIGHT,
) -> list[Registration]:
    """The best few distinct placements of a walk on another, best first.

    Both walks are rasterised with a 1 m cone (smoother than the 0.5 m network input) and
    cross-correlated (FFT) for rotations about the grid centre every ``COARSE_STEP_DEG`` of the
    circle. The local maxima over the angle, best first, are candidates when they are more than
    ``AMBIGUITY_ANGLE_DEG`` from every candidate before them and place the walk's map elsewhere
    (correlation under ``SAME_PLACEMENT_NCC`` with each earlier candidate's placed map, so a symmetric
    walk turned onto itself is not a second candidate). Each candidate is refined every
    ``FINE_STEP_DEG`` around its angle, and its shift below a cell by a parabola through the
    correlation peak.

    Parameters
    ----------
    ref_walk, walk_grid : the two walks, each in its own grid frame.
    params : the grid.
    n_candidates : at most this many placements are returned.
    turn_window_rad : ``(centre, half_width)``: only turns within ``half_width`` of ``centre`` are
        searched (both walks' headings known, e.g. north-referenced); ``None``: the whole circle.
    shift_window_m : ``((dx, dy), radius)``: only shifts (after the turn about the grid centre)
        within ``radius`` metres of ``(dx, dy)`` are searched (the walks' positions known, e.g.
        georeferenced); ``None``, or a window that holds no shift of the grid: every shift.
    end_weight : if > 0, each map also holds a Gaussian bump (``END_SIGMA_M``) of this height at its
        walk's first and last point: walks that begin and end at the room's doors are pulled onto
        each other's ends (their entries and exits meet at the doors), besides their shapes.

    Returns
    -------
    Between 1 and ``n_candidates`` registrations (transforms from the grid frame of ``walk_grid`` to
    that of ``ref_walk``), best score first; each margin is the score minus the next one's (``inf``
    for the last).
    """
    half = params.size_m / 2
    c = params.cell_size_m
    ref = _reg_map(ref_walk, params, end_weight)
    ref_energy = float((ref**2).sum())

    moving = _TurnedMap(walk_grid, params, end_weight=end_weight)
    n_cells = params.n_cells
    allowed = None
    if shift_window_m is not None:
        (cx, cy), radius = shift_window_m
        shift_m = (np.arange(2 * n_cells - 1) - (n_cells - 1)) * c  # of the full correlation
        inside = np.hypot(shift_m[None, :] - cx, shift_m[:, None] - cy) <= radius
        allowed = inside if inside.any() else None

    from scipy import signal  # here: a one-walk plan does not pay for importing scipy.signal

    def at(angle_rad: float) -> tuple[float, RigidTransform, NDArray[np.float64]]:
        turn = RigidTransform(angle_rad, (half, half), (half, half))
        idm = moving.turned(angle_rad)
        corr = signal.fftconvolve(ref, idm[::-1, ::-1], mode="full")
        search = corr if allowed is None else np.where(allowed, corr, -np.inf)
        i, j = np.unravel_index(int(np.argmax(search)), corr.shape)
        norm = np.sqrt(ref_energy * float((idm**2).sum()))
        score = float(corr[i, j] / norm) if norm > 0 else 0.0
        si, sj = int(i) - (idm.shape[0] - 1), int(j) - (idm.shape[1] - 1)
        di = si + _subcell(corr[max(i - 1, 0) : i + 2, j])
        dj = sj + _subcell(corr[i, max(j - 1, 0) : j + 2])
        tf = RigidTransform(0.0, (0.0, 0.0), (dj * c, di * c)).compose(turn)
        return score, tf, _shifted(idm, si, sj)

    # Coarse search over the whole circle (an axis estimate can be off on a short or diagonal walk).
    coarse = np.deg2rad(np.arange(0.0, 360.0, COARSE_STEP_DEG))
    if turn_window_rad is not None:
        centre, half_width = turn_window_rad
        coarse = coarse[[_angle_between(a, centre) <= half_width for a in coarse]]
        if coarse.size == 0:
            coarse = np.array([centre])
    results = [at(a) for a in coarse]
    scores = np.array([r[0] for r in results])
    if turn_window_rad is None:  # a circle: the neighbours wrap around
        local_max = (scores >= np.roll(scores, 1)) & (scores >= np.roll(scores, -1))
    else:  # an arc: its ends have one neighbour
        padded = np.r_[-np.inf, scores, -np.inf]
        local_max = (scores >= padded[:-2]) & (scores >= padded[2:])
    order = np.flatnonzero(local_max)[np.argsort(-scores[local_max], kind="stable")]
    chosen: list[int] = []
    for m in order[: n_candidates + _MAX_ALTERNATIVES]:
        far = all(_angle_between(coarse[m], coarse[q]) > np.deg2rad(AMBIGUITY_ANGLE_DEG) for q in chosen)
        if far and all(_ncc(results[m][2], results[q][2]) < SAME_PLACEMENT_NCC for q in chosen):
            chosen.append(int(m))
        if len(chosen) == n_candidates:
            break
    steps = np.deg2rad(np.arange(-COARSE_STEP_DEG, COARSE_STEP_DEG + 1e-9, FINE_STEP_DEG))
    refined = []
    for m in chosen:
        best = max((at(coarse[m] + d) for d in steps), key=lambda r: r[0])
        refined.append(max(best, results[m], key=lambda r: r[0]))
    refined.sort(key=lambda r: -r[0])
    out = []
    for q, (score, tf, _) in enumerate(refined):
        margin = score - refined[q + 1][0] if q + 1 < len(refined) else np.inf
        out.append(Registration(tf, score, max(margin, 0.0)))
    return out


def _angle_between(a_rad: float, b_rad: float) -> float:
    return float(abs((a_rad - b_rad + np.pi) % (2 * np.pi) - np.pi))


def _shifted(idm: NDArray[np.float64], di: int, dj: int) -> NDArray[np.float64]:
    """A map moved by whole cells (rows ``di``, columns ``dj``), zero where it comes from outside."""
    out = np.zeros_like(idm)
    n0, n1 = idm.shape
    out[max(di, 0) : n0 + min(di, 0), max(dj, 0) : n1 + min(dj, 0)] = idm[
        max(-di, 0) : n0 + min(-di, 0), max(-dj, 0) : n1 + min(-dj, 0)
    ]
    return out


def _ncc(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Normalised correlation (no mean removed) of two maps, 0 if either is empty."""
    norm = np.sqrt(float((a**2).sum()) * float((b**2).sum()))
    return float((a * b).sum() / norm) if norm > 0 else 0.0


COARSE_STEP_DEG = 3.0
FINE_STEP_DEG = 0.5


def _subcell(v: NDArray[np.float64]) -> float:
    """Offset of a peak from its middle sample by a parabola through three samples (0 at the border)."""
    if v.shape[0] != 3:
        return 0.0
    den = v[0] - 2 * v[1] + v[2]
    return float(np.clip(0.5 * (v[0] - v[2]) / den, -0.5, 0.5)) if den < 0 else 0.0
