"""Several walks of one room, each in its own frame, fused into one input.

Each walk is aligned to its own dominant axes and centred (:func:`w2m_core.grid.align_walk`); the
walks are then registered to the first one (:func:`register_to`) by maximising the normalised
cross-correlation of their rasterised paths (a 1 m cone), over rotations (every 3 degrees of the
circle, then 0.5 degrees around the best) and translations (FFT, refined below a cell by a parabola
through the peak).

- *Headings.* Walks dead-reckoned with the Android rotation vector (or an IMU table's orientation)
  are north-up (:attr:`~w2m_core.types.WalkFrame.north_up`); two north-up walks are only searched within
  ``NORTH_UP_TOLERANCE_DEG`` of their relative heading, which removes the turned fits of symmetric
  rooms. Other walks (trajectory files, gyroscope-only headings) are searched over the whole circle.
- *Georeference.* Walks read from ``lon_deg, lat_deg`` trajectories carry a
  :class:`~w2m_core.types.GeoAnchor` (:attr:`~w2m_core.types.WalkFrame.anchor`): two anchored walks are put in one frame through
  WGS84 (:func:`w2m_core.geo.relative_transform`), and the registration then only refines that pose,
  within ``NORTH_UP_TOLERANCE_DEG`` of its turn and ``geo_tolerance_m`` (``GEO_TOLERANCE_M``) of its
  position, so a position fix settles the turned and shifted fits that a symmetric room allows.
- *Ambiguity.* Each registration has a margin (:class:`Registration`): how far its score is ahead of
  the best *different* placement. A walk whose margin is under ``min_margin`` (``MIN_MARGIN``, chosen
  on the validation rooms) is not fused: it stays in the result with its best pose (for drawing and
  the record, :attr:`FusedWalks.fused` is ``False``) but adds no evidence, because a walk in the wrong
  place puts walls, doors and furniture in the wrong place.

The fused walks are then moved together so that the bounding box of their union is centred in the
grid (one walk is centred on its own, as :func:`~w2m_core.grid.align_walk` does).

Stacking rule: the fused input is the pixel-wise **maximum** of the fused walks' registered maps,
which is exactly the inverse-distance map of their union (the distance to a union is the minimum of
the distances), so a cascade trained on single walks takes it as it is for the footprint and the
furniture. The per-walk registered maps are kept beside it (:attr:`FusedWalks.idms`): the cascade's
door stage reads the fused walks' maps one at a time and pools the door probabilities
(:class:`w2m_core.cascade.CascadeParams`, ``door_pooling``). Measured in docs/benchmarks.md
(``benchmarks/eval_fusion.py``, ``benchmarks/eval_registration.py``, ``benchmarks/eval_north_up.py``).

References
----------
Mura et al., "Walk2Map", Eurographics 2021, Sec. 7.2 (several walks of one room stacked).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.geo import relative_transform
from w2m_core.grid import align_walk, inverse_distance_map, walk_idm
from w2m_core.params import GridParams
from w2m_core.types import FramedWalk, RigidTransform, Walk, framed, readonly_array


@dataclass(frozen=True, slots=True, eq=False)
class FusedWalks:
    """Walks registered into the first walk's grid frame.

    Attributes
    ----------
    walks_grid : every walk in the common grid frame.
    transform : the first walk's frame to the common grid frame (results go back through it).
    transforms : each walk's own frame to the common grid frame.
    idm : (n, n) float32, the fused inverse-distance map: the maximum over the fused walks.
    scores : (w,) normalised correlation of each walk with the first one at the chosen registration
        (1.0 for the first walk, and for every walk when they were not registered).
    idms : (w, n, n) float32, each walk's own inverse-distance map in the common grid frame
        (``idm == idms[fused].max(axis=0)``).
    margins : (w,) float64, each walk's :attr:`Registration.margin` (``inf`` for the first walk and
        when the walks were not registered).
    fused : (w,) bool, the walks whose evidence is in ``idm``: the first one and every walk whose
        margin reached ``min_margin`` of :func:`fuse_walks` and whose pose keeps the fused walks
        within one grid. A walk left out still has its best pose
        in ``walks_grid`` and ``transforms`` (for drawing); it just does not vote.
    """

    walks_grid: tuple[Walk, ...]
    transform: RigidTransform
    transforms: tuple[RigidTransform, ...]
    idm: NDArray[np.float32]
    scores: NDArray[np.float64]
    idms: NDArray[np.float32]
    margins: NDArray[np.float64]
    fused: NDArray[np.bool_]

    def __post_init__(self) -> None:
        w = len(self.walks_grid)
        if len(self.transforms) != w or self.scores.shape != (w,):
            raise InvalidInputError(
                f"{w} walks but {len(self.transforms)} transforms and scores of shape {self.scores.shape}"
            )
        if self.idms.ndim != 3 or self.idms.shape != (w, *self.idm.shape):
            raise InvalidInputError(f"idms has shape {self.idms.shape}, expected ({w}, *{self.idm.shape})")
        if self.margins.shape != (w,) or self.fused.shape != (w,) or not bool(self.fused[0]):
            raise InvalidInputError(
                f"{w} walks but margins of shape {self.margins.shape} and fused of shape "
                f"{self.fused.shape}; the first walk is always fused"
            )
        for name in ("idm", "scores", "idms", "margins", "fused"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))

    @property
    def n_walks(self) -> int:
        """Number of fused walks."""
        return len(self.walks_grid)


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


MIN_MARGIN = 0.05
"""Registrations less far ahead of the next placement are not fused. Chosen on the validation rooms of
``benchmarks/eval_fusion.py`` among 0, 0.01, 0.02, 0.03, 0.05, 0.08 and 0.12 (docs/benchmarks.md):
the best four-walk door F1 for north-up walks, and within 0.02 of the best (0.08) for walks of any
heading, whose furniture F1 it keeps."""
GEO_TOLERANCE_M = 3.0
"""How far the registration may move a georeferenced walk from where its anchor puts it, metres: the
error of a position fix indoors, a few metres for fused GNSS and geospatial AR sessions (a room is
about 4-6 m across, so a looser window is no prior at all)."""
NORTH_UP_TOLERANCE_DEG = 40.0
"""Half-width of the turn searched between two north-up walks. The rotation-vector headings of the
24 ILC site-1 recordings (``benchmarks/eval_north_up.py``) lie within 17.4 degrees of their common
mean, so two of them differ by at most about 35 degrees."""


def fuse_walks(
    walks: Sequence[Walk | FramedWalk],
    params: GridParams = GridParams(),
    same_frame: bool = False,
    min_margin: float = MIN_MARGIN,
    geo_tolerance_m: float = GEO_TOLERANCE_M,
    end_weight: float = END_WEIGHT,
) -> FusedWalks:
    """Register walks of one room to the first and fuse their inverse-distance maps.

    Parameters
    ----------
    walks : the room's walks, each in its own frame; the first one sets the frame of the result. A
        :class:`~w2m_core.types.FramedWalk` says what is known of its frame (a bare walk: nothing):
        a walk whose frame is north-up (``WalkFrame.north_up``: dead reckoning with the Android
        rotation vector, x east, y north), registered onto a first walk that is north-up too, is only
        searched within ``NORTH_UP_TOLERANCE_DEG`` of their relative heading, which rules out the
        turned fits of symmetric rooms; a walk anchored like the first (``WalkFrame.anchor``, the
        WGS84 point at its frame's origin) is placed through WGS84, and the registration searches
        only within ``NORTH_UP_TOLERANCE_DEG`` and ``geo_tolerance_m`` of that pose.
    params : the grid.
    same_frame : the walks already share one frame (recorded against a common map, or simulated in
        the room's frame): skip the registration and move every walk with the first walk's alignment.
    min_margin : a registered walk whose :attr:`Registration.margin` is below this is left out of
        the fused map (:attr:`FusedWalks.fused`): its pose is ambiguous, and a walk put in the wrong
        place puts walls, doors and furniture in the wrong place. 0 fuses every walk.
    geo_tolerance_m : how far, metres, the registration may move an anchored walk from where its
        georeference puts it (the position error of the fixes).
    end_weight : weight of the walks' ends in the registration (:func:`register_candidates`).

    Returns
    -------
    The walks in a common grid frame, their transforms, and the fused and per-walk maps. For one walk
    the result is :func:`~w2m_core.grid.align_walk` and :func:`~w2m_core.grid.walk_idm` of it.

    Raises
    ------
    InvalidInputError
        If no walk is given.
    WalkTooLargeError
        If a walk does not fit the grid, or (``same_frame``) the walks together do not. A registered
        walk whose pose would take the fused walks beyond the grid is left out instead (least sure
        first, :attr:`FusedWalks.fused`).
    """
    if not walks:
        raise InvalidInputError("no walk given; pass at least one walk of the room")
    if not geo_tolerance_m > 0:
        raise InvalidInputError(f"geo_tolerance_m={geo_tolerance_m}; it must be positive")
    if not end_weight >= 0:
        raise InvalidInputError(f"end_weight={end_weight}; it must be >= 0 (0: the walks' shapes alone)")
    room = [framed(w) for w in walks]
    north = [w.frame.north_up for w in room]
    geo = [w.frame.anchor for w in room]
    plain = [w.walk for w in room]
    first, tf0 = align_walk(plain[0], params)
    grid_walks, transforms, scores, margins = [first], [tf0], [1.0], [np.inf]
    if same_frame:
        for w in plain[1:]:
            grid_walks.append(Walk(w.t_s, tf0.apply(w.xy_m)))
            transforms.append(tf0)
            scores.append(1.0)
            margins.append(np.inf)
    else:
        half = params.size_m / 2
        for w, w_north, w_geo in zip(plain[1:], north[1:], geo[1:], strict=True):
            aligned, tf = align_walk(w, params)
            window = shift = None
            if north[0] and w_north:  # grid k -> grid 0 turns by the difference of the alignments
                window = (tf0.rotation_rad - tf.rotation_rad, np.deg2rad(NORTH_UP_TOLERANCE_DEG))
            g0 = geo[0]
            if g0 is not None and w_geo is not None:  # where the georeference puts grid k in grid 0
                prior = tf0.compose(relative_transform(w_geo, g0)).compose(tf.inverse())
                window = (prior.rotation_rad, np.deg2rad(NORTH_UP_TOLERANCE_DEG))
                centre = prior.apply(np.array([[half, half]]))[0] - half
                shift = ((float(centre[0]), float(centre[1])), float(geo_tolerance_m))
            reg = register_to(
                first, aligned, params, turn_window_rad=window, shift_window_m=shift, end_weight=end_weight
            )
            grid_walks.append(Walk(aligned.t_s, reg.transform.apply(aligned.xy_m)))
            transforms.append(reg.transform.compose(tf))
            scores.append(reg.score)
            margins.append(reg.margin)
    fused = np.asarray(margins) >= min_margin
    fused[0] = True
    if not same_frame:
        _leave_out_overflow(grid_walks, np.asarray(margins, dtype=np.float64), params, fused)
    if len(grid_walks) > 1:
        grid_walks, transforms = _centre_union(grid_walks, transforms, params, fused)
    idms = np.stack([walk_idm(g, params) for g in grid_walks]).astype(np.float32)
    idm = idms[fused].max(axis=0)
    return FusedWalks(
        tuple(grid_walks),
        transforms[0],
        tuple(transforms),
        idm,
        np.asarray(scores),
        idms,
        np.asarray(margins, dtype=np.float64),
        fused,
    )


def _leave_out_overflow(
    grid_walks: Sequence[Walk], margins: NDArray[np.float64], params: GridParams, fused: NDArray[np.bool_]
) -> None:
    """Unfuse registered walks, least sure first, until the fused ones fit the grid together (in place).

    A registration that puts a walk where the walks no longer fit one grid has gone wrong (or the walk
    is of another room); the walk is left out as an ambiguous one would be, rather than the room lost.
    """
    usable = params.usable_m
    while fused[1:].any():
        pts = np.concatenate([g.xy_m for g, f in zip(grid_walks, fused, strict=True) if f])
        if np.all(pts.max(axis=0) - pts.min(axis=0) <= usable + 1e-9):
            return
        candidates = np.flatnonzero(fused[1:]) + 1
        fused[candidates[np.argmin(margins[candidates])]] = False


def _centre_union(
    grid_walks: list[Walk],
    transforms: list[RigidTransform],
    params: GridParams,
    fused: NDArray[np.bool_],
) -> tuple[list[Walk], list[RigidTransform]]:
    """Shift registered walks so that the bounding box of the fused ones is centred in the grid.

    Raises
    ------
    WalkTooLargeError
        If the fused walks (plus the grid margin on each side) do not fit the grid.
    """
    pts = np.concatenate([g.xy_m for g, f in zip(grid_walks, fused, strict=True) if f])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    usable = params.usable_m
    if np.any(hi - lo > usable + 1e-9):
        raise WalkTooLargeError(
            f"the {int(fused.sum())} registered walks together span {hi[0] - lo[0]:.2f} m x "
            f"{hi[1] - lo[1]:.2f} m, but the grid holds at most {usable:.2f} m; are they of one room? "
            "Plan walks of different rooms on their own"
        )
    shift = params.size_m / 2 - (lo + hi) / 2
    move = RigidTransform(0.0, (0.0, 0.0), (float(shift[0]), float(shift[1])))
    moved = [Walk(g.t_s, g.xy_m + shift) for g in grid_walks]
    return moved, [move.compose(t) for t in transforms]
