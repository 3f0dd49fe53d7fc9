"""A walk's room orientation, chosen by the footprint network's own confidence.

The walk's straight stretches (:func:`w2m_core.grid.dominant_orientation_rad`) often do not run
along the walls: string-pulled walks cut across rooms at any angle. The footprint network, though,
was trained on rooms whose walls lie on the grid axes, and it is confident when the walk it reads is
turned that way. :func:`search_orientation_rad` therefore turns the walk by a set of candidate
angles (a coarse sweep over [-45, 45) degrees plus the cheap estimators' answers), aligns each turn
on the grid exactly as :func:`w2m_core.grid.align_walk` does, runs the network on all of them in one
batch, scores each probability map, and refines around the best one.

Scores (lower is better), each a mean over the cells within ``reach_m`` of the walk:

- ``entropy``: the binary entropy of the interior probability, in bits;
- ``regularised``: the absolute difference between the probability and its own regularised
  footprint (:func:`w2m_core.postprocess.regularise_footprint`, an MRF whose border cost is the
  number of 4-neighbour label changes and so prefers axis-aligned walls);
- ``manhattan``: the share of the interior logit map's gradient that is not along the grid axes,
  ``2 |g_x g_y| / (g_x^2 + g_y^2)`` averaged with the gradient magnitude as weight (logits clipped
  to [-8, 8]; 0 when every edge of the map runs along x or y, 1 when all run at 45 degrees).

The network and its input are parameters: ``make_input`` maps a walk in the grid frame to the
network's (C, n, n) float32 input (``lambda w: walk_idm(w, grid)[None]`` for the shipped single-map
network, ``lambda w: walk_channels(w, grid)`` for a four-map one), and ``footprint`` maps (B, C, n, n)
inputs to (B, 2, n, n) logits (class 1 = interior).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
import torch
from numpy.typing import NDArray
from scipy import ndimage
from shapely.geometry import MultiPoint

from w2m_core.errors import EmptyGeometryError, InvalidInputError, WalkTooLargeError
from w2m_core.grid import align_walk, dominant_orientation_rad, resample_polyline
from w2m_core.params import GridParams
from w2m_core.postprocess import regularise_footprint
from w2m_core.types import Walk

__all__ = [
    "SCORES",
    "OrientationSearchParams",
    "fold_quarter_rad",
    "min_area_rectangle_rad",
    "orientation_candidates_rad",
    "score_interior_maps",
    "search_orientation_rad",
    "search_orientations_by_score_rad",
    "search_orientations_rad",
]

SCORES = ("entropy", "regularised", "manhattan")
"""Names of the scores of a candidate's interior probability map (module docstring)."""

MakeInput = Callable[[Walk], NDArray[np.float32]]
"""A walk in the grid frame to the network's (C, n, n) float32 input."""

_QUARTER = np.pi / 2
_LOGIT_CLIP_P = 1.0 / (1.0 + np.exp(8.0))  # the manhattan score reads logits clipped to [-8, 8]


@dataclass(frozen=True, slots=True)
class OrientationSearchParams:
    """The candidate angles and the score of :func:`search_orientation_rad`.

    Attributes
    ----------
    coarse_step_deg : spacing of the coarse sweep over [-45, 45) degrees.
    refine_step_deg : spacing of the local refinement around the best coarse candidate, degrees.
    refine_span_deg : half-width of the refinement window, degrees (0: no refinement).
    score : one of :data:`SCORES`.
    reach_m : cells whose centre lies within this distance of the walk are scored, metres.
    temperature : the logits are divided by it before the softmax (a calibrated model's temperature).
    batch_size : most candidate maps in one forward pass (bounds memory).
    """

    coarse_step_deg: float = 3.0
    refine_step_deg: float = 0.5
    refine_span_deg: float = 2.0
    score: str = "manhattan"
    reach_m: float = 1.5
    temperature: float = 1.0
    batch_size: int = 256

    def __post_init__(self) -> None:
        if not (0 < self.coarse_step_deg <= 45 and 0 < self.refine_step_deg <= 45):
            raise InvalidInputError(
                f"coarse_step_deg={self.coarse_step_deg}, refine_step_deg={self.refine_step_deg}; "
                "both must lie in (0, 45]"
            )
        if not 0 <= self.refine_span_deg <= 45:
            raise InvalidInputError(f"refine_span_deg={self.refine_span_deg}; use 0 <= span <= 45")
        if self.score not in SCORES:
            raise InvalidInputError(f"score={self.score!r}; use one of {', '.join(SCORES)}")
        if not (self.reach_m > 0 and self.temperature > 0 and self.batch_size >= 1):
            raise InvalidInputError(
                f"reach_m={self.reach_m}, temperature={self.temperature} must be > 0 and "
                f"batch_size={self.batch_size} >= 1"
            )


def fold_quarter_rad(angle_rad: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Angles folded modulo 90 degrees into [-pi/4, pi/4), radians."""
    a = np.asarray(angle_rad, dtype=np.float64)
    out: NDArray[np.float64] = (a + np.pi / 4) % _QUARTER - np.pi / 4
    return out


def _checked_xy(xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
    xy = np.asarray(xy_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InvalidInputError(f"xy_m has shape {xy.shape}, expected (k, 2)")
    if not np.all(np.isfinite(xy)):
        raise InvalidInputError("the walk contains NaN or inf; drop or interpolate those samples")
    if xy.shape[0] < 2 or not np.any(np.abs(xy - xy[0]) > 0):
        raise InvalidInputError(
            "the walk has fewer than two distinct points; an orientation needs a walk that moves"
        )
    return xy


def min_area_rectangle_rad(xy_m: NDArray[np.float64]) -> float:
    """Direction of the walk's minimum-area bounding rectangle, folded into [-pi/4, pi/4), radians.

    Parameters
    ----------
    xy_m : (k, 2) metres with at least two distinct points.
    """
    xy = _checked_xy(xy_m)
    rect = shapely.minimum_rotated_rectangle(MultiPoint(xy))
    c = np.asarray(rect.exterior.coords) if rect.geom_type == "Polygon" else np.asarray(rect.coords)
    d = c[1] - c[0]
    return float(fold_quarter_rad(np.arctan2(d[1], d[0])))


def orientation_candidates_rad(
    xy_m: NDArray[np.float64], params: OrientationSearchParams = OrientationSearchParams()
) -> NDArray[np.float64]:
    """The coarse candidate orientations of a walk.

    Parameters
    ----------
    xy_m : (k, 2) metres, any frame, at least two distinct points.
    params : the coarse spacing.

    Returns
    -------
    (m,) radians in [-pi/4, pi/4), sorted and distinct: every ``coarse_step_deg`` from -45 degrees,
    plus :func:`w2m_core.grid.dominant_orientation_rad` and :func:`min_area_rectangle_rad`.
    Orientations have the meaning of ``dominant_orientation_rad``: turning the walk by minus one
    aligns it.

    Raises
    ------
    InvalidInputError
        Fewer than two distinct points, or NaN / inf.
    """
    xy = _checked_xy(xy_m)
    sweep = np.radians(np.arange(-45.0, 45.0 - 1e-9, params.coarse_step_deg))
    cheap = [dominant_orientation_rad(xy), min_area_rectangle_rad(xy)]
    out = np.unique(np.round(fold_quarter_rad(np.r_[sweep, cheap]), 12))
    return out.astype(np.float64)


def _reach_mask(walk_grid: Walk, grid: GridParams, reach_m: float) -> NDArray[np.bool_]:
    """Cells whose centre lies within ``reach_m`` (about) of the walk (samples every 0.1 m)."""
    n, c = grid.n_cells, grid.cell_size_m
    pts = resample_polyline(walk_grid.xy_m, 0.1)
    ij = np.floor(pts[:, ::-1] / c).astype(np.intp)
    ij = ij[np.all((ij >= 0) & (ij < n), axis=1)]
    on = np.zeros((n, n), bool)
    on[ij[:, 0], ij[:, 1]] = True
    if not on.any():
        return on
    d_cells = ndimage.distance_transform_edt(~on)
    out: NDArray[np.bool_] = np.asarray(d_cells * c <= reach_m, dtype=bool)
    return out


def score_interior_maps(
    p_in: NDArray[np.float32], masks: NDArray[np.bool_], score: str = "entropy"
) -> NDArray[np.float64]:
    """Score interior probability maps (lower is better; module docstring).

    Parameters
    ----------
    p_in : (B, n, n) probabilities of interior in [0, 1].
    masks : (B, n, n) bool, the cells to score (each map needs at least one).
    score : one of :data:`SCORES`.

    Returns
    -------
    (B,) float64 scores; ``inf`` where a mask is empty (or, for ``regularised``, the regularised
    footprint is empty).

    Examples
    --------
    A confident map scores lower than an undecided one:

    >>> p = np.stack([np.full((4, 4), 0.99), np.full((4, 4), 0.5)]).astype(np.float32)
    >>> np.round(score_interior_maps(p, np.ones((2, 4, 4), bool)), 3)
    array([0.081, 1.   ])
    """
    p = np.asarray(p_in, dtype=np.float64)
    m = np.asarray(masks, dtype=bool)
    if p.ndim != 3 or m.shape != p.shape:
        raise InvalidInputError(f"p_in has shape {p.shape} and masks {m.shape}; expected two (B, n, n)")
    if score not in SCORES:
        raise InvalidInputError(f"score={score!r}; use one of {', '.join(SCORES)}")
    count = m.sum(axis=(1, 2)).astype(np.float64)
    if score == "entropy":
        q = np.clip(p, 1e-7, 1 - 1e-7)
        cell = -(q * np.log2(q) + (1 - q) * np.log2(1 - q))
    elif score == "regularised":
        cell = np.empty_like(p)
        for b in range(p.shape[0]):
            try:
                reg = regularise_footprint(np.clip(p[b], 0.0, 1.0))
            except EmptyGeometryError:
                cell[b] = np.inf
                continue
            cell[b] = np.abs(p[b] - reg)
    else:
        q = np.clip(p, _LOGIT_CLIP_P, 1 - _LOGIT_CLIP_P)
        gy, gx = np.gradient(np.log(q / (1 - q)), axis=(1, 2))
        energy = gx**2 + gy**2
        mag = np.sqrt(energy)
        off = np.where(energy > 1e-12, 2 * np.abs(gx * gy) / np.maximum(energy, 1e-12), 0.0)
        num = np.where(m, mag * off, 0.0).sum(axis=(1, 2))
        den = np.where(m, mag, 0.0).sum(axis=(1, 2))
        with np.errstate(invalid="ignore", divide="ignore"):
            out_m = np.where((count > 0) & (den > 0), num / np.maximum(den, 1e-12), np.inf)
        return np.asarray(out_m, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        total = np.where(m, cell, 0.0).sum(axis=(1, 2))
    out: NDArray[np.float64] = np.where(count > 0, total / np.maximum(count, 1.0), np.inf)
    return out


def _module_device(net: torch.nn.Module) -> torch.device:
    for t in net.parameters():
        return t.device
    return torch.device("cpu")


def _score_candidates(
    walks: Sequence[Walk],
    angles_rad: Sequence[NDArray[np.float64]],
    footprint: torch.nn.Module,
    make_input: MakeInput,
    grid: GridParams,
    params: OrientationSearchParams,
    score_names: Sequence[str],
) -> dict[str, list[NDArray[np.float64]]]:
    """Each walk's scores at each of its candidate orientations (``inf`` where the turn does not fit)."""
    jobs = [(w, k) for w, a in enumerate(angles_rad) for k in range(len(a))]
    scores = {name: [np.full(len(a), np.inf) for a in angles_rad] for name in score_names}
    n = grid.n_cells
    device = _module_device(footprint)
    for lo in range(0, len(jobs), params.batch_size):
        kept: list[tuple[int, int]] = []
        inputs: list[NDArray[np.float32]] = []
        masks: list[NDArray[np.bool_]] = []
        for w, k in jobs[lo : lo + params.batch_size]:
            try:
                walk_grid, _ = align_walk(walks[w], grid, rotation_rad=-float(angles_rad[w][k]))
            except WalkTooLargeError:
                continue
            x = np.asarray(make_input(walk_grid), dtype=np.float32)
            if x.ndim != 3 or x.shape[1:] != (n, n):
                raise InvalidInputError(f"make_input returned shape {x.shape}, expected (C, {n}, {n})")
            kept.append((w, k))
            inputs.append(x)
            masks.append(_reach_mask(walk_grid, grid, params.reach_m))
        if not kept:
            continue
        with torch.inference_mode():
            logits = footprint(torch.from_numpy(np.stack(inputs)).to(device))
        if logits.ndim != 4 or logits.shape[0] != len(kept) or logits.shape[1] != 2:
            raise InvalidInputError(
                f"footprint returned shape {tuple(logits.shape)}, expected ({len(kept)}, 2, {n}, {n})"
            )
        p = torch.softmax(logits.float() / params.temperature, dim=1)[:, 1].cpu().numpy()
        for name in score_names:
            values = score_interior_maps(p, np.stack(masks), name)
            for (w, k), v in zip(kept, values, strict=True):
                scores[name][w][k] = v
    return scores


def search_orientations_by_score_rad(
    walks: Sequence[Walk],
    footprint: torch.nn.Module,
    make_input: MakeInput,
    grid: GridParams = GridParams(),
    params: OrientationSearchParams = OrientationSearchParams(),
    scores: Sequence[str] | None = None,
) -> dict[str, NDArray[np.float64]]:
    """:func:`search_orientations_rad` for several scores at once, sharing the coarse forward pass.

    Parameters
    ----------
    walks, footprint, make_input, grid, params : as in :func:`search_orientations_rad`.
    scores : names from :data:`SCORES`; by default ``(params.score,)``.

    Returns
    -------
    Per score, the (len(walks),) orientations in radians, [-pi/4, pi/4).
    """
    names = (params.score,) if scores is None else tuple(scores)
    for name in names:
        if name not in SCORES:
            raise InvalidInputError(f"score={name!r}; use one of {', '.join(SCORES)}")
    if footprint.training:
        raise InvalidInputError(
            "the footprint module is in training mode (batch norm would mix the candidates); call .eval()"
        )
    coarse = [orientation_candidates_rad(w.xy_m, params) for w in walks]
    coarse_scores = _score_candidates(walks, coarse, footprint, make_input, grid, params, names)
    result: dict[str, NDArray[np.float64]] = {}
    steps = np.radians(
        np.arange(-params.refine_span_deg, params.refine_span_deg + 1e-9, params.refine_step_deg)
    )
    for name in names:
        best = np.empty(len(walks))
        for i, (a, s) in enumerate(zip(coarse, coarse_scores[name], strict=True)):
            if np.any(np.isfinite(s)):
                best[i] = a[int(np.argmin(s))]
            elif _fits_nowhere(walks[i], a, grid):
                raise WalkTooLargeError(
                    f"walk {i} fits the {grid.usable_m:.2f} m grid at none of its candidate orientations; "
                    "split the walk into single rooms"
                )
            else:
                best[i] = dominant_orientation_rad(walks[i].xy_m)  # no map could be scored
        if params.refine_span_deg > 0:
            fine = [b + steps for b in best]
            fine_scores = _score_candidates(walks, fine, footprint, make_input, grid, params, (name,))[name]
            for i, (a, s) in enumerate(zip(fine, fine_scores, strict=True)):
                if np.any(np.isfinite(s)):
                    best[i] = a[int(np.argmin(s))]
        result[name] = fold_quarter_rad(best)
    return result


def search_orientations_rad(
    walks: Sequence[Walk],
    footprint: torch.nn.Module,
    make_input: MakeInput,
    grid: GridParams = GridParams(),
    params: OrientationSearchParams = OrientationSearchParams(),
) -> NDArray[np.float64]:
    """:func:`search_orientation_rad` for several walks, their candidates batched together.

    Parameters
    ----------
    walks : the walks, each in its own frame.
    footprint, make_input, grid, params : as in :func:`search_orientation_rad`.

    Returns
    -------
    (len(walks),) orientations in radians, [-pi/4, pi/4).

    Raises
    ------
    InvalidInputError
        A walk has fewer than two distinct points, the module is in training mode, or the network or
        ``make_input`` returns the wrong shape.
    WalkTooLargeError
        A walk fits the grid at none of its candidate orientations.
    """
    return search_orientations_by_score_rad(walks, footprint, make_input, grid, params)[params.score]


def _fits_nowhere(walk: Walk, angles_rad: NDArray[np.float64], grid: GridParams) -> bool:
    for theta in angles_rad:
        try:
            align_walk(walk, grid, rotation_rad=-float(theta))
        except WalkTooLargeError:
            continue
        return False
    return True


def search_orientation_rad(
    walk: Walk,
    footprint: torch.nn.Module,
    make_input: MakeInput,
    grid: GridParams = GridParams(),
    params: OrientationSearchParams = OrientationSearchParams(),
) -> float:
    """The walk's room orientation: the candidate turn on which the footprint network is surest.

    Parameters
    ----------
    walk : the walk in its own frame.
    footprint : eval-mode module, (B, C, n, n) float32 input to (B, 2, n, n) logits (1 = interior).
    make_input : a walk in the grid frame to the (C, n, n) float32 input of ``footprint``.
    grid : the grid.
    params : candidates and score.

    Returns
    -------
    Orientation in radians, [-pi/4, pi/4), with the meaning of
    :func:`w2m_core.grid.dominant_orientation_rad`: align with
    ``align_walk(walk, grid, rotation_rad=-search_orientation_rad(...))``.

    Raises
    ------
    InvalidInputError
        Fewer than two distinct points (``Walk`` itself rejects NaN / inf), a module in training
        mode, or wrong shapes from ``make_input`` or ``footprint``.
    WalkTooLargeError
        The walk fits the grid at none of its candidate orientations.
    """
    return float(search_orientations_rad([walk], footprint, make_input, grid, params)[0])
