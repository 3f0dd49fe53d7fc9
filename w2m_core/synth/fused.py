"""Training samples for rooms with several walks: fused maps with the errors of real registration.

The footprint network learnt how far walls lie beyond *one* walk; on the fused map of several walks
(their union) it pushes walls outward, and where a registration is a little off the fused map shows a
room a little larger and blurred. :func:`fused_training_sample` makes the maps a network for such rooms
learns from: a room of the data set with four walks; walks 2 to ``n`` are moved into frames of their
own (any heading and position, or north-up with a heading error, as phone recordings are), registered
back onto the first walk by :func:`w2m_core.fusion.fuse_walks` (walks it leaves out stay out), and
drawn where the registration put them, in the room's grid frame, so that the labels of the sample
stay exact. The map is the pixel-wise maximum of the fused walks' maps, as at inference.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from w2m_core.fusion import fuse_walks
from w2m_core.grid import walk_idm
from w2m_core.synth.dataset import Sample, SampleSpec, make_sample
from w2m_core.types import FramedWalk, Walk, WalkFrame

__all__ = ["FusedSample", "fused_training_sample", "turned_walk"]

NORTH_UP_HEADING_STD_DEG = 8.3
"""Heading error of a north-up walk: the spread of the ILC recordings' rotation-vector headings
(``benchmarks/eval_north_up.py``)."""


@dataclass(frozen=True, slots=True, eq=False)
class FusedSample:
    """A fused input and the room it came from.

    Attributes
    ----------
    sample : the room, its labels and its four walks (grid frame).
    walk_idms : (n_fused, n, n) float32, the maps of the fused walks, each where the registration put
        it (the first walk's first), what the door stage reads; ``idm`` is their maximum.
    n_walks : walks drawn for the room (2-4).
    n_fused : walks whose evidence is in ``idm`` (the first always).
    north_up : whether the walks were registered as north-up walks.
    walks_grid : the fused walks where the registration put them (grid frame), in the order of
        ``walk_idms``: what the walk channels of cascade v2 are drawn from.
    """

    sample: Sample
    walk_idms: NDArray[np.float32]
    n_walks: int
    n_fused: int
    north_up: bool
    walks_grid: tuple[Walk, ...] = ()

    @property
    def idm(self) -> NDArray[np.float32]:
        """(n, n) float32, the fused map: the pixel-wise maximum of ``walk_idms``, as at inference."""
        fused: NDArray[np.float32] = self.walk_idms.max(axis=0)
        return fused


def turned_walk(walk: Walk, angle_rad: float, shift_m: NDArray[np.float64] | float = 0.0) -> Walk:
    """The walk turned by ``angle_rad`` about its frame's origin, then moved by ``shift_m`` (metres).

    The frame of its own a walk lands in when another recording made it (same times).
    """
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return Walk(walk.t_s, walk.xy_m @ np.array([[c, -s], [s, c]]).T + shift_m)


def fused_training_sample(
    index: int, spec: SampleSpec, rng: np.random.Generator, end_weight: float = 0.0
) -> FusedSample:
    """Room ``index`` of ``spec`` (four walks), fused from 2-4 of its walks as registration places them.

    Parameters
    ----------
    index : the room index (its split is :func:`w2m_core.synth.dataset.split_of` of it).
    spec : the data set; ``walks_per_room`` is replaced by 4.
    rng : draws the number of walks (2, 3 or 4, equally likely), the heading kind (north-up or any,
        equally likely) and the frames the walks are moved into.
    end_weight : weight of the walks' ends in their registration (:func:`w2m_core.fusion.fuse_walks`);
        0, the shapes alone, is how the shipped fused networks were trained (``w2m-cascade-1.2``'s and
        ``w2m-cascade-2.1``'s), so ``make train`` remakes them; inference weighs the ends
        (:data:`w2m_core.fusion.END_WEIGHT`).

    Returns
    -------
    :class:`FusedSample`.

    Raises
    ------
    InvalidInputError
        If the room cannot be generated.
    """
    s = make_sample(index, replace(spec, walks_per_room=4))
    n = int(rng.choice([2, 3, 4]))
    north = bool(rng.integers(2))
    walks = list(s.walks[:n])
    if north:
        heading = rng.normal(0.0, np.deg2rad(NORTH_UP_HEADING_STD_DEG), n)
        moved = [walks[0]] + [
            turned_walk(w, float(h - heading[0]), rng.uniform(-50.0, 50.0, 2))
            for w, h in zip(walks[1:], heading[1:], strict=True)
        ]
    else:
        moved = [walks[0]] + [
            turned_walk(w, float(rng.uniform(-np.pi, np.pi)), rng.uniform(-50.0, 50.0, 2)) for w in walks[1:]
        ]
    f = fuse_walks(
        [FramedWalk(w, WalkFrame(north_up=north)) for w in moved], spec.grid, end_weight=end_weight
    )
    maps, placed = [s.idm[0]], [walks[0]]
    for k in range(1, n):
        if f.fused[k]:  # where the registration put walk k, in the first walk's (= the grid's) frame
            placed.append(Walk(moved[k].t_s, f.transform.apply_inverse(f.transforms[k].apply(moved[k].xy_m))))
            maps.append(walk_idm(placed[-1], spec.grid))
    walk_idms = np.stack(maps).astype(np.float32)
    return FusedSample(s, walk_idms, n, int(f.fused.sum()), north, tuple(placed))
