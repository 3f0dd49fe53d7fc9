"""The most samples a walk is planned from: longer walks are planned from an evenly thinned copy.

Planning costs grow faster than the walk's samples (the inverse-distance map simplifies the whole
polyline), so a walk of more than :data:`MAX_PLAN_SAMPLES` samples is planned from every k-th sample,
its first and last kept (:func:`decimate_walk`). Kept samples are ``k = ceil((n - 1) / 19 999)``
samples apart: 2 for a 100 Hz walk of up to 6.7 minutes (a walker at 1.4 m/s moves 2.8 cm between
them), 10 for 33 minutes at 100 Hz (14 cm, about half a cell). Walks within the limit are planned
from every sample, unchanged. The stored walk keeps every sample. The rule and its measured cost are in docs/operations.md
("Limits and error classes") and docs/benchmarks.md ("Planning cost by walk length").
"""

from __future__ import annotations

import math

import numpy as np

from w2m_core.errors import InvalidInputError
from w2m_core.types import FramedWalk, Walk

__all__ = ["MAX_PLAN_SAMPLES", "bounded_walk", "decimate_walk"]

MAX_PLAN_SAMPLES = 20_000
"""Samples of one walk that planning reads at most (:func:`decimate_walk`)."""


def decimate_walk(walk: Walk, max_samples: int = MAX_PLAN_SAMPLES) -> Walk:
    """``walk`` thinned evenly to at most ``max_samples`` samples, its first and last sample kept.

    Samples ``0, k, 2k, ...`` and the last one are kept, with ``k = ceil((n - 1) / (max_samples - 1))``
    for a walk of ``n > max_samples`` samples; a walk within the limit is returned as it is (the same
    object). Times are kept, so the time a walker spent somewhere is still the time between kept
    samples.

    Parameters
    ----------
    walk : any walk.
    max_samples : at least 2.

    Returns
    -------
    A :class:`~w2m_core.types.Walk` of at most ``max_samples`` samples.

    Examples
    --------
    >>> import numpy as np
    >>> w = Walk(np.arange(10.0), np.c_[np.arange(10.0), np.zeros(10)])
    >>> decimate_walk(w, 4).t_s.tolist()
    [0.0, 3.0, 6.0, 9.0]
    >>> decimate_walk(w, 5).t_s.tolist()
    [0.0, 3.0, 6.0, 9.0]
    >>> decimate_walk(w, 10) is w
    True
    """
    if max_samples < 2:
        raise InvalidInputError(f"max_samples={max_samples}; a walk needs at least 2 samples")
    n = walk.n_samples
    if n <= max_samples:
        return walk
    step = math.ceil((n - 1) / (max_samples - 1))
    keep = np.r_[np.arange(0, n - 1, step), n - 1]
    return Walk(walk.t_s[keep], walk.xy_m[keep])


def bounded_walk(walk: Walk | FramedWalk, max_samples: int = MAX_PLAN_SAMPLES) -> Walk | FramedWalk:
    """:func:`decimate_walk` of a walk, or of a framed walk's walk (its frame kept)."""
    if isinstance(walk, FramedWalk):
        thin = decimate_walk(walk.walk, max_samples)
        return walk if thin is walk.walk else FramedWalk(thin, walk.frame)
    return decimate_walk(walk, max_samples)
