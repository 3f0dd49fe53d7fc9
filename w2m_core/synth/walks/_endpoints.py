"""Where a planned walk starts and ends: doors, or a random free cell."""

from __future__ import annotations

import numpy as np

from w2m_core.synth.walks._room import Room, Waypoint


def start_and_end(room: Room, rng: np.random.Generator) -> tuple[Waypoint | None, Waypoint | None]:
    """The door a walk starts at and the door it ends at (``None``: no door, or no door at the end)."""
    if not room.doors:
        return None, None
    doors = room.doors
    s = int(rng.integers(len(doors)))
    if rng.random() >= room.params.end_at_door_prob:
        return doors[s], None
    if len(doors) == 1:
        return doors[s], doors[s]
    others = [k for k in range(len(doors)) if k != s]
    return doors[s], doors[others[int(rng.integers(len(others)))]]


def other_waypoint(room: Room, rng: np.random.Generator, node: int) -> Waypoint:
    """A random free cell other than ``node`` (the component has at least two)."""
    others = np.nonzero(np.arange(room.n_nodes) != node)[0]
    others = others[room.free[room.node_ij[others, 0], room.node_ij[others, 1]]]
    k = int(others[rng.integers(others.size)])
    return Waypoint(k, room.centre(room.node_ij[k])[0])
