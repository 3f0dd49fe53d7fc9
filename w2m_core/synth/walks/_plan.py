"""A walk through a labelled grid: a path from one of the planners, then timed."""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.synth.walks._params import BEHAVIOURS, Behaviour, WalkSimParams
from w2m_core.synth.walks._room import Room
from w2m_core.synth.walks._route import RouteFinder
from w2m_core.synth.walks._timing import time_path
from w2m_core.synth.walks._tour import plan_tour
from w2m_core.synth.walks._visits import plan_visits
from w2m_core.synth.walks._wander import plan_wander
from w2m_core.types import FloorPlanGrid, Walk

__all__ = ["plan_path", "simulate_walk"]

F64 = NDArray[np.float64]

_PLANNERS = {"tour": plan_tour, "visits": plan_visits, "wander": plan_wander}


def plan_path(
    grid: FloorPlanGrid,
    rng: np.random.Generator,
    behaviour: Behaviour = "tour",
    params: WalkSimParams = WalkSimParams(),
) -> F64:
    """A walking path through the free space of a labelled grid.

    Parameters
    ----------
    grid : the labelled floor-plan grid; the walk stays in its largest connected free region.
    rng : random generator; the same seed gives the same path.
    behaviour : ``"tour"`` (paper Sec. 6), ``"visits"`` or ``"wander"``; see :mod:`w2m_core.synth.walks`.
    params : simulation parameters.

    Returns
    -------
    (k, 2) float64, vertices of the path, metres, grid frame. It starts at the cell in front of a
    door when the grid has a door. Consecutive vertices are distinct.

    Raises
    ------
    InvalidInputError
        If the grid has no interior, no free cell, or no two connected free cells, or the behaviour
        is unknown.
    """
    if behaviour not in _PLANNERS:
        raise InvalidInputError(f"behaviour={behaviour!r}; use one of {list(BEHAVIOURS)}")
    room = Room(grid, params)
    routes = RouteFinder(room)
    path = routes.smooth(_PLANNERS[behaviour](room, routes, rng))
    if path.shape[0] < 2:
        path = np.concatenate([path, path + 1e-3])
    return path


def simulate_walk(
    grid: FloorPlanGrid,
    rng: np.random.Generator,
    behaviour: Behaviour | None = None,
    params: WalkSimParams = WalkSimParams(),
) -> Walk:
    """A simulated, timed walk through a labelled grid (grid frame, metres).

    Parameters
    ----------
    grid : the labelled floor-plan grid.
    rng : random generator; the same seed gives the same walk.
    behaviour : ``"tour"``, ``"visits"`` or ``"wander"``; ``None`` draws one with
        ``params.behaviour_probs`` (by default tour 0.6, visits 0.25, wander 0.15).
    params : simulation parameters.

    Returns
    -------
    Walk in the grid frame; ``t_s`` starts at 0.

    Raises
    ------
    InvalidInputError
        See :func:`plan_path`.
    """
    if behaviour is None:
        behaviour = draw_behaviour(rng, params)
    path = plan_path(grid, rng, behaviour, params)
    return time_path(path, rng, params)


def draw_behaviour(rng: np.random.Generator, params: WalkSimParams = WalkSimParams()) -> Behaviour:
    """One behaviour drawn with ``params.behaviour_probs``, one draw of ``rng``.

    :func:`simulate_walk` draws its behaviour so when given none.
    """
    names = list(params.behaviour_probs)
    w = np.array([params.behaviour_probs[k] for k in names], dtype=np.float64)
    return cast(Behaviour, names[int(rng.choice(len(names), p=w / w.sum()))])
