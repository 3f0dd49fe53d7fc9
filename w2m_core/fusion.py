"""Several walks of one room, each in its own frame, fused into one input.

Each walk is aligned to its own dominant axes and centred (:func:`w2m_core.grid.align_walk`); the
walks are then registered to the first one (:func:`w2m_core.registration.register_to`, re-exported
here) by maximising the normalised cross-correlation of their rasterised paths (a 1 m cone, with a bump
at each walk's entry and exit), over rotations (every 3 degrees of the circle, then 0.5 degrees around
the best) and translations (FFT, refined below a cell by a parabola through the peak).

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

from w2m_core.errors import InvalidInputError, WalkTooLargeError
from w2m_core.geo import relative_transform
from w2m_core.grid import align_walk, walk_idm
from w2m_core.params import GridParams
from w2m_core.registration import (  # re-exported: the registration is part of fusing walks
    AMBIGUITY_ANGLE_DEG as AMBIGUITY_ANGLE_DEG,
)
from w2m_core.registration import COARSE_STEP_DEG as COARSE_STEP_DEG
from w2m_core.registration import END_SIGMA_M as END_SIGMA_M
from w2m_core.registration import END_WEIGHT as END_WEIGHT
from w2m_core.registration import FINE_STEP_DEG as FINE_STEP_DEG
from w2m_core.registration import REGISTRATION_CUTOFF_M as REGISTRATION_CUTOFF_M
from w2m_core.registration import SAME_PLACEMENT_NCC as SAME_PLACEMENT_NCC
from w2m_core.registration import Registration as Registration
from w2m_core.registration import register_candidates as register_candidates
from w2m_core.registration import register_to as register_to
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
