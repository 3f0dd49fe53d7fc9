"""Simulated walking trajectories through a labelled floor-plan grid (paper Sec. 6).

Three behaviours turn a :class:`~w2m_core.types.FloorPlanGrid` into a geometric path (grid frame,
metres) with :func:`plan_path`; :func:`time_path` turns a path into a timed :class:`~w2m_core.types.Walk`;
:func:`simulate_walk` does both; :func:`apply_odometry_error` makes a walk look measured.

Behaviours
----------
``"tour"`` (the paper's scheme, after DISCOMAN)
    The free space shrunk by one cell along walls and furniture is covered by stratified samples,
    one per 2 m x 2 m block, drawn with probability proportional to the distance to occupied space
    (walls, outside, furniture). A travelling-salesman order (nearest neighbour + 2-opt on geodesic
    distances) visits the samples, a loop around every connected furniture region (through four
    points sampled around its bounding box, dropped when one falls in occupied or outer space) and
    the inside cell of every door. Consecutive points are joined by shortest paths through the
    shrunk free space (leaving it only where it disconnects them); paths that end at a door use the
    whole free space. The walk starts at a door when the room has one and ends at a door with
    probability ``end_at_door_prob``.
``"visits"`` (goal-directed)
    Enter at a door, walk to a few furniture items (a free cell next to each) and points of interest
    (open floor or the front of a wall), in random order, now and then going back to the entrance
    between two of them, and leave through a door with probability ``end_at_door_prob``.
``"wander"`` (exploratory)
    Enter at a door, then a random walk with momentum (a heading random walk pulled weakly toward an
    unvisited part of the room) that reflects off obstacles, until a drawn fraction of the room's
    1 m blocks is covered; then, with probability ``end_at_door_prob``, back to a door.

Every grid path is string-pulled into an any-angle polyline (line of sight in free space with a
clearance of ``los_clearance_m``) and rounded with a bounded Chaikin pass that keeps every corner cut
in free space. Paths therefore never cross furniture, walls or outside cells.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sec. 6, "Simulation of walking trajectories".

Kirsanov, Gazizov, et al. "DISCOMAN: Dataset of Indoor SCenes for Odometry, Mapping And Navigation."
IROS 2019.
"""

from w2m_core.synth.walks._ends import WalkEndParams, vary_walk_ends
from w2m_core.synth.walks._odometry_error import apply_odometry_error
from w2m_core.synth.walks._params import BEHAVIOURS, Behaviour, OdometryErrorParams, WalkSimParams
from w2m_core.synth.walks._plan import draw_behaviour, plan_path, simulate_walk
from w2m_core.synth.walks._timing import time_path

__all__ = [
    "BEHAVIOURS",
    "Behaviour",
    "OdometryErrorParams",
    "WalkEndParams",
    "WalkSimParams",
    "apply_odometry_error",
    "draw_behaviour",
    "plan_path",
    "simulate_walk",
    "time_path",
    "vary_walk_ends",
]
