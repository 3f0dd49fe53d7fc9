"""From a walk to the grid: dominant orientation, alignment and the inverse-distance map.

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 3.2 (inverse-distance input, 0.5 m cut-off).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import special
from shapely.geometry import LineString, Point

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.grid._bound import decimate_walk
from w2m_core.grid._dfpg import cell_centres_m
from w2m_core.params import GridParams
from w2m_core.types import RigidTransform, Walk


def resample_polyline(xy_m: NDArray[np.float64], step_m: float) -> NDArray[np.float64]:
    """Points every ``step_m`` metres along a polyline (first and last point kept).

    Parameters
    ----------
    xy_m : (k, 2) metres.   step_m : spacing, metres (> 0).

    Returns
    -------
    (p, 2) metres; a stationary polyline gives its first point only.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    if not step_m > 0:
        raise InvalidInputError(f"step_m={step_m}; it must be positive")
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return xy[:1].copy()
    keep = np.concatenate([[True], seg > 0])
    s, pts = s[keep], xy[keep]
    q = np.arange(0.0, s[-1], step_m)
    q = np.append(q, s[-1]) if s[-1] - q[-1] > 1e-9 else q
    out: NDArray[np.float64] = np.c_[np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])]
    return out


_MAX_EXACT_VOTES = 20_000
_VOTE_BINS = 14_400


def dominant_orientation_rad(
    xy_m: NDArray[np.float64],
    stretch_m: float = 1.0,
    straightness: float = 0.97,
    kappa: float = 20.0,
) -> float:
    """The walk's dominant axis direction modulo 90 degrees, estimated from its straight stretches.

    The polyline is resampled every 0.1 m; chords of length ``stretch_m`` whose arc is at most
    ``1 / straightness`` times longer are straight stretches. Their directions, folded modulo 90
    degrees (angle times four), vote with a von Mises kernel of concentration ``kappa``; the peak,
    refined by a local circular mean, is the answer. The peak is found on 720 bins of the 4-theta
    circle, the kernel sums computed in full only where the maximum can lie (:func:`_peak_bin`).
    Past 20 000 stretches (a walk of 2 km) the votes are binned at 0.025 degrees of the 4-theta
    circle first, so the cost stays bounded.

    Parameters
    ----------
    xy_m : (k, 2) metres, any frame.
    stretch_m : chord length that defines a stretch, metres.
    straightness : chord / arc ratio above which a stretch counts as straight.
    kappa : concentration of the voting kernel on the 4-theta circle.

    Returns
    -------
    Angle in radians in [-pi/4, pi/4): rotating the walk by minus this angle aligns its stretches
    with the x and y axes. 0 if the walk has no straight stretch.
    """
    pts = resample_polyline(np.asarray(xy_m, dtype=np.float64), 0.1)
    w = max(1, round(stretch_m / 0.1))
    if pts.shape[0] <= w:
        return 0.0
    chord = pts[w:] - pts[:-w]
    chord_len = np.linalg.norm(chord, axis=1)
    arc = 0.1 * w
    ok = chord_len >= straightness * arc * 0.999
    if not np.any(ok):
        ok = chord_len >= 0.5 * arc
        if not np.any(ok):
            return 0.0
    theta4 = 4.0 * np.arctan2(chord[ok, 1], chord[ok, 0])
    wts = chord_len[ok]
    phi = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    if theta4.shape[0] > _MAX_EXACT_VOTES:  # a walk of kilometres: the votes binned at 0.00625 degrees
        bins = np.arange(_VOTE_BINS) * (2 * np.pi / _VOTE_BINS) - np.pi
        k = np.floor((theta4 + np.pi) / (2 * np.pi) * _VOTE_BINS).astype(np.int64) % _VOTE_BINS
        counts = np.asarray(np.bincount(k, weights=wts, minlength=_VOTE_BINS), dtype=np.float64)
        theta_v, wts_v = bins + np.pi / _VOTE_BINS, counts
    else:
        theta_v, wts_v = theta4, wts
    peak = phi[_peak_bin(theta_v, wts_v, phi, kappa)]
    near = np.cos(theta4 - peak) > np.cos(np.pi / 4)  # votes within 22.5 deg of the peak in theta
    ref = np.angle(np.sum(wts[near] * np.exp(1j * theta4[near]))) if np.any(near) else peak
    ang = float(ref) / 4.0
    return float((ang + np.pi / 4) % (np.pi / 2) - np.pi / 4)


def _vote_scores(
    theta_v: NDArray[np.float64], wts_v: NDArray[np.float64], phi: NDArray[np.float64], kappa: float
) -> NDArray[np.float64]:
    """(len(phi),) the von Mises vote score at each ``phi``: the sum of ``wts_v`` times the kernel."""
    out: NDArray[np.float64] = (
        wts_v[None, :] * np.exp(kappa * (np.cos(theta_v[None, :] - phi[:, None]) - 1.0))
    ).sum(axis=1)
    return out


def _peak_bin(
    theta_v: NDArray[np.float64], wts_v: NDArray[np.float64], phi: NDArray[np.float64], kappa: float
) -> int:
    """``argmax`` of :func:`_vote_scores` over ``phi``, computing it only where the maximum can be.

    The score is a sum of von Mises kernels; its Fourier series
    ``e^-kappa sum_m I_m(kappa) sum_v w_v cos(m (theta_v - phi))``, cut after the terms that matter
    (:func:`_fourier_basis`), is within ``margin`` of the score everywhere: the terms left out, and
    rounding with a wide allowance. Only the bins whose series value is within ``2 margin`` of the
    series' maximum can hold the score's maximum; the score itself is computed there, in the bins'
    order, so the first maximum is found as ``np.argmax`` of the whole would find it. The answer is
    that of the full computation, for ``(terms + candidates) x votes`` work instead of
    ``len(phi) x votes``.
    """
    basis, bessel, tail = _fourier_basis(float(kappa), phi.tobytes())
    terms = bessel.shape[0] - 1
    if terms >= phi.shape[0] // 4:  # a kernel too sharp for the series to save work
        return int(np.argmax(_vote_scores(theta_v, wts_v, phi, kappa)))
    # sum_v w_v e^{i m theta_v}, m = 1 .. terms, from the powers of e^{i theta_v}; products and sums,
    # not matrix products, which would wake BLAS's threads (spinning ones, beside planning workers)
    powers = np.cumprod(np.broadcast_to(np.exp(1j * theta_v), (terms, theta_v.shape[0])), axis=0)
    f = (powers * wts_v).sum(axis=1)
    series = bessel[0] * float(wts_v.sum()) + 2.0 * (basis * (bessel[1:] * f)).sum(axis=1).real
    margin = (tail + 1e-9) * float(np.abs(wts_v).sum())
    candidates = np.flatnonzero(series >= series.max() - 2.0 * margin)
    exact = _vote_scores(theta_v, wts_v, phi[candidates], kappa)
    return int(candidates[int(np.argmax(exact))])


@functools.lru_cache(maxsize=8)
def _fourier_basis(
    kappa: float, phi_bytes: bytes
) -> tuple[NDArray[np.complex128], NDArray[np.float64], float]:
    """The cut Fourier series of the von Mises kernel of ``kappa`` at the bins ``phi``.

    Returns ``e^{-i m phi}`` (len(phi), terms) for m = 1 .. terms, ``I_m(kappa) e^-kappa`` (terms + 1,)
    for m = 0 .. terms, and the bound ``2 sum_{m > terms} I_m(kappa) e^-kappa`` on the left-out part
    per unit of vote weight; terms is the fewest that bring that bound below 1e-12.
    """
    phi = np.frombuffer(phi_bytes, dtype=np.float64)
    bessel = special.ive(np.arange(0, 4 * int(kappa) + 200), kappa)
    tails = 2.0 * np.cumsum(bessel[::-1])[::-1]  # tails[m] = 2 sum_{j >= m} I_j e^-kappa
    terms = int(np.argmax(tails < 1e-12)) - 1
    basis = np.exp(-1j * np.outer(phi, np.arange(1, terms + 1)))
    return basis, bessel[: terms + 1], float(tails[terms + 1])


def align_walk(
    walk: Walk,
    params: GridParams = GridParams(),
    rotation_rad: float | None = None,
) -> tuple[Walk, RigidTransform]:
    """Rotate a walk onto its dominant axes and centre its bounding box in the grid.

    Parameters
    ----------
    walk : the walk, in its own frame.
    params : the grid.
    rotation_rad : rotation to apply (counter-clockwise); by default minus the estimated
        :func:`dominant_orientation_rad`.

    Returns
    -------
    aligned : the walk in the grid frame (same ``t_s``).
    transform : walk frame to grid frame; ``transform.apply_inverse`` maps results back.

    Raises
    ------
    WalkTooLargeError
        If the rotated walk's bounding box (plus the grid margin on each side) exceeds the grid;
        at once, before any work that grows with the walk's extent, when no rotation could fit it
        (a far outlier, a sample at 1e308 m).
    """
    usable = params.usable_m
    box = walk.xy_m.max(axis=0) - walk.xy_m.min(axis=0)
    with np.errstate(over="ignore"):
        diagonal_m = float(np.hypot(box[0], box[1]))
    if not diagonal_m <= 2.0 * usable:  # no turn fits it (a walk that fits has a box diagonal <= 2 x usable)
        raise WalkTooLargeError(
            f"the walk spans {box[0]:.4g} m x {box[1]:.4g} m, but the grid holds at most {usable:.2f} m "
            f"({params.n_cells} cells of {params.cell_size_m} m less a margin of {params.margin_cells} "
            "cells) in any direction; split the walk into single rooms or remove its outlying samples"
        )
    rot = -dominant_orientation_rad(walk.xy_m) if rotation_rad is None else float(rotation_rad)
    c, s = np.cos(rot), np.sin(rot)
    rotated = walk.xy_m @ np.array([[c, -s], [s, c]]).T
    lo, hi = rotated.min(axis=0), rotated.max(axis=0)
    extent = hi - lo
    if np.any(extent > usable):
        raise WalkTooLargeError(
            f"the walk spans {extent[0]:.2f} m x {extent[1]:.2f} m after alignment, but the grid holds "
            f"at most {usable:.2f} m ({params.n_cells} cells of {params.cell_size_m} m less a margin of "
            f"{params.margin_cells} cells); split the walk into single rooms"
        )
    centre_rot = (lo + hi) / 2.0
    centre_walk = np.array([[c, s], [-s, c]]) @ centre_rot  # inverse rotation
    half = params.size_m / 2.0
    transform = RigidTransform(rot, (float(centre_walk[0]), float(centre_walk[1])), (half, half))
    return Walk(walk.t_s, transform.apply(walk.xy_m)), transform


def walk_fit_problem(walk: Walk, params: GridParams = GridParams()) -> str | None:
    """Why ``walk`` cannot be planned on the grid on its own (it does not fit), or ``None`` when it fits.

    The reason is :func:`align_walk`'s :class:`~w2m_core.errors.WalkTooLargeError` message, for the
    walk turned by its dominant orientation as planning turns it (walks of more than
    :data:`~w2m_core.grid.MAX_PLAN_SAMPLES` samples thinned first). A walk whose bounding-box diagonal
    fits the grid fits at every turn and is accepted at once.
    """
    box = walk.xy_m.max(axis=0) - walk.xy_m.min(axis=0)
    with np.errstate(over="ignore"):
        if float(np.hypot(box[0], box[1])) <= params.usable_m:
            return None
    try:
        align_walk(decimate_walk(walk), params)
    except WalkTooLargeError as exc:
        return str(exc)
    return None


def inverse_distance_map(
    xy_grid_m: NDArray[np.float64],
    n_cells: int = 64,
    cell_size_m: float = 0.25,
    cutoff_m: float = 0.5,
) -> NDArray[np.float32]:
    """The inverse-distance map I^walk: 1 on the path, falling linearly to 0 at ``cutoff_m``.

    Distances are from each cell centre to the walk polyline (its segments, not only its samples).

    Parameters
    ----------
    xy_grid_m : (k, 2) grid-frame metres, k >= 1.
    n_cells : cells per side.   cell_size_m : metres.   cutoff_m : metres.

    Returns
    -------
    (n, n) float32 in [0, 1], ``[i, j]`` for the cell of row i (y) and column j (x).
    """
    xy = np.asarray(xy_grid_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
        raise InvalidInputError(f"xy_grid_m has shape {xy.shape}, expected (k, 2) with k >= 1")
    if not np.all(np.isfinite(xy)):
        raise InvalidInputError("xy_grid_m contains NaN or inf")
    out = np.zeros((n_cells, n_cells), dtype=np.float32)
    centres = cell_centres_m(n_cells, cell_size_m)
    lo, hi = xy.min(axis=0) - cutoff_m, xy.max(axis=0) + cutoff_m
    j0, i0 = np.maximum(np.floor(lo / cell_size_m).astype(int), 0)
    j1, i1 = np.minimum(np.ceil(hi / cell_size_m).astype(int), n_cells)
    if j1 <= j0 or i1 <= i0:
        return out
    sub = centres[i0:i1, j0:j1]
    moving = np.any(np.abs(np.diff(xy, axis=0)) > 0, axis=1) if xy.shape[0] > 1 else np.zeros(0, bool)
    if moving.any():
        keep = np.concatenate([[True], moving])
        geom = LineString(xy[keep]).simplify(0.002)
    else:
        geom = Point(xy[0])
    d = shapely.distance(shapely.points(sub[..., 0], sub[..., 1]), geom)
    out[i0:i1, j0:j1] = np.clip(1.0 - d / cutoff_m, 0.0, 1.0)
    return out


def walk_idm(walk_grid: Walk, params: GridParams = GridParams()) -> NDArray[np.float32]:
    """:func:`inverse_distance_map` of a walk already in the grid frame."""
    return inverse_distance_map(walk_grid.xy_m, params.n_cells, params.cell_size_m, params.idm_cutoff_m)


def fit_rigid_transform(src_m: NDArray[np.float64], dst_m: NDArray[np.float64]) -> RigidTransform:
    """The rotation and translation that best map points ``src_m`` onto ``dst_m`` (least squares).

    The 2-D Kabsch fit (no scaling, no reflection), returned as a :class:`RigidTransform` from the
    ``src`` frame to the ``dst`` frame.

    Parameters
    ----------
    src_m, dst_m : (n, 2) float, the same n >= 2 points in two frames, metres.

    Raises
    ------
    InvalidInputError
        Shapes differ, fewer than two points, or the points are all the same.

    Examples
    --------
    >>> import numpy as np
    >>> src = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    >>> t = RigidTransform(0.5, (0.0, 0.0), (3.0, -1.0))
    >>> fit = fit_rigid_transform(src, t.apply(src))
    >>> round(fit.rotation_rad, 6), np.allclose(fit.apply(src), t.apply(src))
    (0.5, True)
    """
    a = np.asarray(src_m, dtype=np.float64)
    b = np.asarray(dst_m, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 2:
        raise InvalidInputError(
            f"need two (n, 2) arrays of the same n >= 2 points, got {a.shape} and {b.shape}"
        )
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    if not np.any(np.abs(a - ca) > 0):
        raise InvalidInputError("the points are all the same; a rotation cannot be fitted")
    angle = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
    return RigidTransform(angle, (float(ca[0]), float(ca[1])), (float(cb[0]), float(cb[1])))


def walks_in_first_frame(
    transform: RigidTransform, walks: Sequence[Walk], walks_grid: Sequence[Walk]
) -> list[RigidTransform]:
    """Each walk's own frame to the first walk's frame, from their registered positions on a grid.

    Parameters
    ----------
    transform : the first walk's frame to the grid frame (a plan's ``transform``).
    walks : the walks, each in its own frame.
    walks_grid : the same walks registered into the grid frame (a plan's ``walks_grid``), sample for
        sample.

    Returns
    -------
    list of RigidTransform
        One per walk; the first is the identity (up to rounding).
    """
    if len(walks) != len(walks_grid):
        raise InvalidInputError(f"{len(walks)} walks but {len(walks_grid)} registered walks")
    back = transform.inverse()
    return [back.compose(fit_rigid_transform(w.xy_m, g.xy_m)) for w, g in zip(walks, walks_grid, strict=True)]
