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

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, cast, get_args

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.signal import lfilter
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from w2m_core.errors import InvalidInputError
from w2m_core.types import Cell, FloorPlanGrid, Walk

__all__ = [
    "BEHAVIOURS",
    "Behaviour",
    "OdometryErrorParams",
    "WalkSimParams",
    "apply_odometry_error",
    "plan_path",
    "simulate_walk",
    "time_path",
]

Behaviour = Literal["tour", "visits", "wander"]
BEHAVIOURS: tuple[Behaviour, ...] = cast(tuple[Behaviour, ...], get_args(Behaviour))

F64 = NDArray[np.float64]
Bool = NDArray[np.bool_]
Int = NDArray[np.intp]


def _check_range(name: str, r: tuple[float, float], lo: float = 0.0, strict_lo: bool = False) -> None:
    a, b = float(r[0]), float(r[1])
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise InvalidInputError(f"{name}={r}; expected a finite (low, high) pair with low <= high")
    if a < lo or (strict_lo and a <= lo):
        raise InvalidInputError(f"{name}={r}; the low end must be {'>' if strict_lo else '>='} {lo}")


class _FrozenProbs(Mapping[str, float]):
    """A read-only, hashable mapping (so that parameter objects stay hashable)."""

    __slots__ = ("_d",)

    def __init__(self, d: Mapping[str, float]) -> None:
        self._d = {str(k): float(v) for k, v in d.items()}

    def __getitem__(self, key: str) -> float:
        return self._d[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._d.items())))

    def __repr__(self) -> str:
        return repr(self._d)


def _default_behaviour_probs() -> Mapping[str, float]:
    return _FrozenProbs({"tour": 0.6, "visits": 0.25, "wander": 0.15})


@dataclass(frozen=True, slots=True)
class WalkSimParams:
    """Parameters of the walk simulation (paper Sec. 6 and the extra behaviours).

    Attributes
    ----------
    speed_range_mps : walking speed, drawn once per walk, metres per second.
    speed_variation_frac : relative amplitude of the slow speed variation along the walk (the
        speed stays inside ``speed_range_mps``).
    speed_wavelength_range_m : wavelengths of the slow speed variation, metres of path.
    rate_range_hz : sampling rate, drawn once per walk, hertz.
    block_size_m : side of the blocks of the stratified sampling ("tour"), metres.
    wall_buffer_cells : cells by which the free space is shrunk along walls and furniture for
        sampling and routing.
    outside_shrunk_cost : cost factor of grid edges outside the shrunk free space; a large value
        keeps paths in the shrunk space unless it disconnects their ends.
    los_clearance_m : clearance kept from occupied cells by string pulling (box half-width), metres.
    smoothing_cut_m : largest corner cut of the first Chaikin pass, metres (halved at each pass).
    smoothing_passes : number of Chaikin passes.
    loop_margin_range_m : distance of the four loop points outside a furniture bounding box, metres.
    end_at_door_prob : probability that a walk ends at a door (when the room has doors).
    pause_prob_per_s : rate of pauses, per second of walking.
    pause_range_s : duration of a pause, seconds.
    sway_amplitude_m : amplitude of the sway while standing still, metres.
    min_speed_factor : the lowest fraction of the walking speed kept when slowing down for turns,
        pauses and at the start and end.
    ramp_m : path length over which the walker speeds up and slows down at starts, stops and
        pauses, metres.
    turn_window_m : half-width of the path window over which the heading change is measured for
        slowing down at turns, metres.
    visits_n_furniture_max : most furniture items visited ("visits").
    visits_n_poi_range : how many extra points of interest are visited ("visits").
    visits_return_prob : probability of going back to the entrance between two visits.
    wander_coverage_range : fraction of the room's 1 m blocks a wander covers.
    wander_clearance_range_m : clearance a wander keeps from obstacles, metres (at most one cell).
    wander_turn_rad_per_sqrt_m : heading random-walk intensity of a wander, rad per sqrt(metre).
    wander_goal_pull_per_m : how fast the wander heading turns toward its current goal, per metre.
    wander_max_length_m : longest wander, metres.
    behaviour_probs : probability of each behaviour when :func:`simulate_walk` draws one; normalised.
        Stored as a read-only, hashable mapping.
    """

    speed_range_mps: tuple[float, float] = (0.7, 1.4)
    speed_variation_frac: float = 0.1
    speed_wavelength_range_m: tuple[float, float] = (4.0, 20.0)
    rate_range_hz: tuple[float, float] = (10.0, 50.0)
    block_size_m: float = 2.0
    wall_buffer_cells: int = 1
    outside_shrunk_cost: float = 10.0
    los_clearance_m: float = 0.1
    smoothing_cut_m: float = 0.3
    smoothing_passes: int = 3
    loop_margin_range_m: tuple[float, float] = (0.3, 0.8)
    end_at_door_prob: float = 0.7
    pause_prob_per_s: float = 0.03
    pause_range_s: tuple[float, float] = (0.5, 3.0)
    sway_amplitude_m: float = 0.02
    min_speed_factor: float = 0.4
    ramp_m: float = 0.5
    turn_window_m: float = 0.4
    visits_n_furniture_max: int = 4
    visits_n_poi_range: tuple[int, int] = (1, 3)
    visits_return_prob: float = 0.3
    wander_coverage_range: tuple[float, float] = (0.3, 0.7)
    wander_clearance_range_m: tuple[float, float] = (0.15, 0.25)
    wander_turn_rad_per_sqrt_m: float = 0.6
    wander_goal_pull_per_m: float = 1.0
    wander_max_length_m: float = 150.0
    behaviour_probs: Mapping[str, float] = field(default_factory=_default_behaviour_probs)

    def __post_init__(self) -> None:
        _check_range("speed_range_mps", self.speed_range_mps, strict_lo=True)
        _check_range("speed_wavelength_range_m", self.speed_wavelength_range_m, strict_lo=True)
        _check_range("rate_range_hz", self.rate_range_hz, strict_lo=True)
        _check_range("loop_margin_range_m", self.loop_margin_range_m)
        _check_range("pause_range_s", self.pause_range_s, strict_lo=True)
        _check_range(
            "visits_n_poi_range", (float(self.visits_n_poi_range[0]), float(self.visits_n_poi_range[1]))
        )
        _check_range("wander_coverage_range", self.wander_coverage_range)
        _check_range("wander_clearance_range_m", self.wander_clearance_range_m, strict_lo=True)
        if self.wander_coverage_range[1] > 1.0:
            raise InvalidInputError(
                f"wander_coverage_range={self.wander_coverage_range}; fractions lie in [0, 1]"
            )
        checks: list[tuple[str, float, bool]] = [
            ("speed_variation_frac", self.speed_variation_frac, 0 <= self.speed_variation_frac < 1),
            ("block_size_m", self.block_size_m, self.block_size_m > 0),
            ("wall_buffer_cells", self.wall_buffer_cells, self.wall_buffer_cells >= 0),
            ("outside_shrunk_cost", self.outside_shrunk_cost, self.outside_shrunk_cost >= 1),
            ("los_clearance_m", self.los_clearance_m, self.los_clearance_m >= 0),
            ("smoothing_cut_m", self.smoothing_cut_m, self.smoothing_cut_m >= 0),
            ("smoothing_passes", self.smoothing_passes, self.smoothing_passes >= 0),
            ("end_at_door_prob", self.end_at_door_prob, 0 <= self.end_at_door_prob <= 1),
            ("pause_prob_per_s", self.pause_prob_per_s, self.pause_prob_per_s >= 0),
            ("sway_amplitude_m", self.sway_amplitude_m, self.sway_amplitude_m >= 0),
            ("min_speed_factor", self.min_speed_factor, 0 < self.min_speed_factor <= 1),
            ("ramp_m", self.ramp_m, self.ramp_m >= 0),
            ("turn_window_m", self.turn_window_m, self.turn_window_m > 0),
            ("visits_n_furniture_max", self.visits_n_furniture_max, self.visits_n_furniture_max >= 0),
            ("visits_return_prob", self.visits_return_prob, 0 <= self.visits_return_prob <= 1),
            (
                "wander_turn_rad_per_sqrt_m",
                self.wander_turn_rad_per_sqrt_m,
                self.wander_turn_rad_per_sqrt_m >= 0,
            ),
            ("wander_goal_pull_per_m", self.wander_goal_pull_per_m, 0 <= self.wander_goal_pull_per_m <= 5),
            ("wander_max_length_m", self.wander_max_length_m, self.wander_max_length_m > 0),
        ]
        for name, value, ok in checks:
            if not (ok and math.isfinite(float(value))):
                raise InvalidInputError(f"{name}={value} is out of range; see WalkSimParams' docstring")
        probs = dict(self.behaviour_probs)
        unknown = set(probs) - set(BEHAVIOURS)
        if unknown:
            raise InvalidInputError(
                f"behaviour_probs names unknown behaviours {sorted(unknown)}; use {list(BEHAVIOURS)}"
            )
        vals = np.array(list(probs.values()), dtype=np.float64)
        if vals.size == 0 or not np.all(np.isfinite(vals)) or np.any(vals < 0) or vals.sum() <= 0:
            raise InvalidInputError(f"behaviour_probs={probs}; give non-negative weights with a positive sum")
        object.__setattr__(self, "behaviour_probs", _FrozenProbs(probs))


@dataclass(frozen=True, slots=True)
class OdometryErrorParams:
    """Errors of inertial odometry, for "measured-like" walks.

    The heading error ``psi(t) = b t + sigma W(t)`` (``W`` a standard Wiener process, ``t`` from the
    first sample) rotates every displacement; a scale error ``1 + e`` stretches it; a correlated
    position noise is added on top. The walker stands still, holding the phone, before and after.

    Attributes
    ----------
    heading_bias_range_rad_per_s : the yaw-rate bias ``b`` is drawn uniformly in this range, rad/s.
    heading_rw_rad_per_sqrt_s : ``sigma``, heading random-walk intensity, rad per sqrt(second).
    scale_error_range : the scale error ``e`` is drawn uniformly in this range (0.05 = 5 % too long).
    noise_std_m : standard deviation of the position noise, metres.
    noise_corr_time_s : correlation time of the position noise, seconds (0: white noise).
    still_start_range_s : duration of standing still before the walk, seconds.
    still_end_range_s : duration of standing still after the walk, seconds.
    jitter_std_m : standard deviation of the hand jitter while standing still, metres.
    """

    heading_bias_range_rad_per_s: tuple[float, float] = (-0.003, 0.003)
    heading_rw_rad_per_sqrt_s: float = 0.003
    scale_error_range: tuple[float, float] = (-0.05, 0.05)
    noise_std_m: float = 0.02
    noise_corr_time_s: float = 0.5
    still_start_range_s: tuple[float, float] = (1.0, 4.0)
    still_end_range_s: tuple[float, float] = (1.0, 4.0)
    jitter_std_m: float = 0.01

    def __post_init__(self) -> None:
        _check_range("heading_bias_range_rad_per_s", self.heading_bias_range_rad_per_s, lo=-math.inf)
        _check_range("scale_error_range", self.scale_error_range, lo=-1.0, strict_lo=True)
        _check_range("still_start_range_s", self.still_start_range_s)
        _check_range("still_end_range_s", self.still_end_range_s)
        for name in ("heading_rw_rad_per_sqrt_s", "noise_std_m", "noise_corr_time_s", "jitter_std_m"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise InvalidInputError(f"{name}={v}; it must be finite and >= 0")


# --------------------------------------------------------------------------------------------------
# The room: cropped masks, distance map, grid graphs, doors
# --------------------------------------------------------------------------------------------------

_PAD = 2  # OUT cells kept around the interior when cropping
_NONE = -9999  # scipy's "no predecessor"


@dataclass(slots=True)
class _Waypoint:
    node: int
    xy: F64
    is_door: bool = False


class _Room:
    """Everything a planner needs about one grid, computed once per call (cropped to the interior)."""

    def __init__(self, grid: FloorPlanGrid, params: WalkSimParams) -> None:
        cells = np.asarray(grid.cells)
        interior = cells != Cell.OUT
        if not interior.any():
            raise InvalidInputError(
                "the grid has no interior cell (every cell is OUT); a walk needs a room with IN cells"
            )
        free_full = cells == Cell.IN
        if not free_full.any():
            raise InvalidInputError(
                "the grid has no free cell (the interior is all furniture); a walk needs IN cells"
            )
        c = float(grid.cell_size_m)
        rows = np.nonzero(interior.any(axis=1))[0]
        cols = np.nonzero(interior.any(axis=0))[0]
        r0, r1, c0, c1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
        padded = np.pad(cells, _PAD)
        crop = padded[r0 : r1 + 1 + 2 * _PAD, c0 : c1 + 1 + 2 * _PAD]
        self.c = c
        self.params = params
        self.off_ij = (r0 - _PAD, c0 - _PAD)  # crop (a, b) is grid cell (a + off_i, b + off_j)
        self.origin = np.array([(c0 - _PAD) * c, (r0 - _PAD) * c], dtype=np.float64)
        free = crop == Cell.IN
        self.furniture = crop == Cell.FURN
        self.shape = free.shape
        # every point is clamped into the outer ring of OUT cells (the crop has _PAD >= 2 of them)
        self._hi = np.array([free.shape[1] - 1.0 - 1e-9, free.shape[0] - 1.0 - 1e-9])
        # distance (cells) from free cell centres to the nearest occupied cell centre
        self.dist = np.asarray(ndimage.distance_transform_edt(free), dtype=np.float64)

        # grid graph on all free cells (8-connected, no corner cutting); components
        node_of = np.full(free.shape, -1, dtype=np.intp)
        n_nodes = int(free.sum())
        node_of[free] = np.arange(n_nodes)
        self.node_ij = np.argwhere(free)  # (N, 2) crop (row, col), row-major = node order
        u, v, length = _grid_edges(free, node_of, c)
        self.n_nodes = n_nodes
        if u.size:
            _, comp = connected_components(
                csr_matrix((np.ones(u.size), (u, v)), shape=(n_nodes, n_nodes)), directed=False
            )
        else:
            comp = np.arange(n_nodes)
        sizes = np.bincount(comp)
        best = int(np.argmax(sizes))
        if sizes[best] < 2:
            raise InvalidInputError(
                "the free space has no two connected free cells; a walk needs room to move"
            )
        in_comp = comp == best
        self.free = np.zeros_like(free)
        self.free[self.node_ij[in_comp, 0], self.node_ij[in_comp, 1]] = True
        shrunk = self.free.copy()
        if params.wall_buffer_cells > 0:
            shrunk = (
                ndimage.binary_erosion(
                    free, structure=np.ones((3, 3), bool), iterations=params.wall_buffer_cells, border_value=0
                )
                & self.free
            )
        self.shrunk = np.asarray(shrunk, dtype=bool)
        self.node_of = np.where(self.free, node_of, -1)

        cost = np.where(self.shrunk, 1.0, params.outside_shrunk_cost)[free]
        w_pen = length * 0.5 * (cost[u] + cost[v])
        uu, vv = np.concatenate([u, v]), np.concatenate([v, u])
        self.g_full = csr_matrix((np.concatenate([length, length]), (uu, vv)), shape=(n_nodes, n_nodes))
        self.g_pen = csr_matrix((np.concatenate([w_pen, w_pen]), (uu, vv)), shape=(n_nodes, n_nodes))
        self._rows: dict[tuple[bool, int], tuple[F64, NDArray[np.int32]]] = {}
        self.doors = self._find_doors(grid)
        self._allowed = self.shrunk.copy()

    # ---- coordinates ------------------------------------------------------------------------------
    def centre(self, ij: Int) -> F64:
        """(k, 2) metres of crop cells (k, 2) (row, col)."""
        ij = np.asarray(ij).reshape(-1, 2)
        return self.origin + (ij[:, ::-1].astype(np.float64) + 0.5) * self.c

    def _grid_coords(self, xy: F64) -> F64:
        """(k, 2) continuous (col, row) crop coordinates, clamped into the crop's outer OUT ring."""
        q = (np.asarray(xy, dtype=np.float64).reshape(-1, 2) - self.origin) / self.c
        return np.clip(q, 1.0, self._hi)

    def cell_of(self, xy: F64) -> tuple[Int, Int]:
        """Crop (rows, cols) of the cells holding the points (points outside map to OUT cells)."""
        q = self._grid_coords(xy).astype(np.intp)
        return q[:, 1], q[:, 0]

    def clear(self, xy: F64, r_m: float, mask: Bool | None = None) -> Bool:
        """(k,) whether the box of half-width ``r_m`` (<= one cell) around each point lies in ``mask``."""
        m = (self.free if mask is None else mask).ravel()
        q = self._grid_coords(xy)
        r = min(r_m / self.c, 0.999)
        offs = (-r, r) if r <= 0.5 else (-r, 0.0, r)
        w = self.shape[1]
        ok = np.ones(q.shape[0], dtype=bool)
        for dy in offs:
            row = (q[:, 1] + dy).astype(np.intp) * w
            for dx in offs:
                ok &= m[row + (q[:, 0] + dx).astype(np.intp)]
        return ok

    # ---- doors ------------------------------------------------------------------------------------
    def _find_doors(self, grid: FloorPlanGrid) -> list[_Waypoint]:
        """One waypoint per straight run of door segments: the interior cell in front of its middle."""
        n = grid.n_cells
        interior = np.asarray(grid.cells) != Cell.OUT
        found: list[tuple[int, int]] = []
        for door, structure, horizontal in (
            (grid.door_h, np.array([[0, 0, 0], [1, 1, 1], [0, 0, 0]]), True),
            (grid.door_v, np.array([[0, 1, 0], [0, 1, 0], [0, 1, 0]]), False),
        ):
            if not door.any():
                continue
            labels, k = ndimage.label(door, structure=structure)
            idx = np.argwhere(labels > 0)
            lab = labels[idx[:, 0], idx[:, 1]]
            order = np.lexsort((idx[:, 1], idx[:, 0], lab))
            idx, lab = idx[order], lab[order]
            starts = np.searchsorted(lab, np.arange(1, k + 1))
            ends = np.searchsorted(lab, np.arange(1, k + 1), side="right")
            for s, e in zip(starts, ends, strict=True):
                i, j = (int(x) for x in idx[(s + e - 1) // 2])
                # (above, below) of a horizontal segment, (right, left) of a vertical one
                sides = [(i, j), (i - 1, j)] if horizontal else [(i, j), (i, j - 1)]
                for a, b in sides:
                    if 0 <= a < n and 0 <= b < n and interior[a, b]:
                        found.append((a - self.off_ij[0], b - self.off_ij[1]))
                        break
        doors: list[_Waypoint] = []
        seen: set[int] = set()
        far: tuple[NDArray[np.intp], ...] | None = None
        for a, b in found:
            if not self.free[a, b]:
                if self.furniture[a, b]:  # a door blocked by furniture: use the nearest free cell
                    if far is None:
                        _, inds = ndimage.distance_transform_edt(~self.free, return_indices=True)
                        far = (inds[0], inds[1])
                    a, b = int(far[0][a, b]), int(far[1][a, b])
                else:
                    continue  # the door opens onto another, unreachable part of the free space
            node = int(self.node_of[a, b])
            if node < 0 or node in seen:
                continue
            seen.add(node)
            doors.append(_Waypoint(node, self.centre(np.array([a, b]))[0], True))
        return doors

    # ---- shortest paths ---------------------------------------------------------------------------
    def ensure(self, full: bool, nodes: Sequence[int]) -> None:
        """Run Dijkstra (once, batched) from every node not yet done, on the chosen graph."""
        todo = sorted({int(x) for x in nodes if (full, int(x)) not in self._rows})
        if not todo:
            return
        g = self.g_full if full else self.g_pen
        dist, pred = dijkstra(g, directed=True, indices=todo, return_predecessors=True)
        for k, src in enumerate(todo):
            self._rows[(full, src)] = (dist[k], pred[k])

    def dist_row(self, full: bool, src: int) -> F64:
        self.ensure(full, [src])
        return self._rows[(full, src)][0]

    def trace(self, full: bool, src: int, dst: int) -> Int:
        """Grid nodes of the shortest path from ``src`` to ``dst`` (both included)."""
        self.ensure(full, [src])
        pred = self._rows[(full, src)][1]
        path = [dst]
        node = dst
        while node != src:
            node = int(pred[node])
            if node == _NONE:
                raise InvalidInputError("internal: no path between two free cells of one component")
            path.append(node)
        path.reverse()
        return np.asarray(path, dtype=np.intp)

    def leg(self, a: _Waypoint, b: _Waypoint) -> F64:
        """The string-pulled any-angle polyline from ``a`` to ``b`` (metres, (k, 2))."""
        if a.node == b.node:
            return np.stack([a.xy, b.xy])
        if b.is_door and not a.is_door:
            nodes = self.trace(True, b.node, a.node)[::-1]
        else:
            nodes = self.trace(a.is_door or b.is_door, a.node, b.node)
        ij = self.node_ij[nodes]
        pts = self.centre(ij)
        pts[0], pts[-1] = a.xy, b.xy
        # allowed: the shrunk space plus a one-cell neighbourhood of the path where it leaves it
        out = ij[~self.shrunk[ij[:, 0], ij[:, 1]]]
        if out.size:
            nb = (out[:, None, :] + _NB9[None]).reshape(-1, 2)
            nb = nb[
                (nb[:, 0] >= 0) & (nb[:, 0] < self.shape[0]) & (nb[:, 1] >= 0) & (nb[:, 1] < self.shape[1])
            ]
            self._allowed[nb[:, 0], nb[:, 1]] = self.free[nb[:, 0], nb[:, 1]]
            try:
                return self._pull(pts)
            finally:
                self._allowed[nb[:, 0], nb[:, 1]] = self.shrunk[nb[:, 0], nb[:, 1]]
        return self._pull(pts)

    def route(self, waypoints: Sequence[_Waypoint]) -> F64:
        """Concatenated legs through the waypoints, in order."""
        pen = [w.node for w in waypoints if not w.is_door]
        self.ensure(False, pen)
        self.ensure(True, [w.node for w in waypoints if w.is_door])
        parts = [waypoints[0].xy[None, :]]
        for a, b in itertools.pairwise(waypoints):
            parts.append(self.leg(a, b)[1:])
        return np.concatenate(parts)

    # ---- any-angle paths --------------------------------------------------------------------------
    def _visible(self, p0: F64, q: F64) -> Bool:
        """(k,) whether each segment p0 -> q[k] stays in the allowed cells with clearance."""
        d = q - p0
        length = np.hypot(d[:, 0], d[:, 1])
        step = 0.25 * self.c
        cnt = np.ceil(length / step).astype(np.intp) + 1
        starts = np.concatenate([[0], np.cumsum(cnt)[:-1]])
        seg = np.repeat(np.arange(q.shape[0]), cnt)
        local = np.arange(int(cnt.sum())) - starts[seg]
        t = local / np.maximum(cnt[seg] - 1, 1)
        pts = p0 + t[:, None] * d[seg]
        i, j = self.cell_of(pts)
        ok = self._allowed[i, j] & self.clear(pts, self.params.los_clearance_m)
        return np.asarray(np.logical_and.reduceat(ok, starts))

    def _pull(self, pts: F64) -> F64:
        """Greedy string pulling of a grid path (line of sight to the farthest reachable vertex)."""
        m = pts.shape[0]
        if m <= 2:
            return pts
        out = [0]
        i = 0
        while i < m - 1:
            span = m - 1 - i
            offs = np.unique(np.concatenate([_OFFSETS[span > _OFFSETS], [span]]))
            cand = i + offs
            vis = self._visible(pts[i], pts[cand])
            k = int(np.argmin(vis)) if not vis.all() else vis.size
            if k == vis.size:
                nxt = int(cand[-1])
            else:
                lo = int(cand[k - 1]) if k > 0 else i + 1
                hi = int(cand[k])
                if hi - lo > 1:
                    inner = np.arange(lo + 1, hi)
                    vis2 = self._visible(pts[i], pts[inner])
                    k2 = int(np.argmin(vis2)) if not vis2.all() else vis2.size
                    nxt = lo + k2
                else:
                    nxt = lo
            out.append(nxt)
            i = nxt
        return pts[out]

    def smooth(self, pts: F64) -> F64:
        """Bounded Chaikin corner cutting; a corner is kept where its cut would leave free space."""
        p = _dedupe(pts)
        r_chk = min(0.5 * self.params.los_clearance_m, 0.05)
        for k in range(self.params.smoothing_passes):
            cut = self.params.smoothing_cut_m / 2**k
            if p.shape[0] < 3 or cut <= 0:
                break
            prev, mid, nxt = p[:-2], p[1:-1], p[2:]
            vp, vn = prev - mid, nxt - mid
            lp, ln = np.hypot(vp[:, 0], vp[:, 1]), np.hypot(vn[:, 0], vn[:, 1])
            a = mid + vp * np.minimum(0.25, cut / np.maximum(lp, 1e-12))[:, None]
            b = mid + vn * np.minimum(0.25, cut / np.maximum(ln, 1e-12))[:, None]
            cosang = np.sum(vp * vn, axis=1) / np.maximum(lp * ln, 1e-12)
            bend = cosang > -0.9994  # more than ~2 degrees off straight
            t = np.linspace(0.0, 1.0, 7)
            chord = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
            ok = self.clear(chord.reshape(-1, 2), r_chk).reshape(chord.shape[:2]).all(axis=1) & bend
            pairs = np.stack([np.where(ok[:, None], a, mid), np.where(ok[:, None], b, mid)], axis=1)
            keep = np.stack([np.ones_like(ok), ok], axis=1).ravel()
            p = np.concatenate([p[:1], pairs.reshape(-1, 2)[keep], p[-1:]])
        return p

    # ---- sampling helpers -------------------------------------------------------------------------
    def candidates(self) -> tuple[Int, Int]:
        mask = self.shrunk if self.shrunk.any() else self.free
        ii, jj = np.nonzero(mask)
        return ii, jj

    def waypoint(self, i: int, j: int, rng: np.random.Generator, jitter: bool) -> _Waypoint:
        xy = self.centre(np.array([i, j]))[0]
        if jitter and self.shrunk[i, j]:
            xy = xy + rng.uniform(-0.4, 0.4, 2) * self.c
        return _Waypoint(int(self.node_of[i, j]), xy)

    def weighted_choice(self, ii: Int, jj: Int, rng: np.random.Generator, k: int = 1) -> Int:
        """Indices of ``k`` distinct cells drawn with probability proportional to their distance map."""
        w = self.dist[ii, jj]
        key = rng.exponential(size=ii.size) / np.maximum(w, 1e-9)
        return np.argsort(key)[:k]


_NB9 = np.array([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)], dtype=np.intp)
_OFFSETS = np.unique(np.round(1.5 ** np.arange(30)).astype(np.intp))


def _grid_edges(free: Bool, node_of: Int, c: float) -> tuple[Int, Int, F64]:
    """Undirected 8-connected edges between free cells; diagonals need both side cells free."""
    h, w = free.shape
    us: list[Int] = []
    vs: list[Int] = []
    ls: list[F64] = []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        si, ti = slice(0, h - di), slice(di, h)
        if dj >= 0:
            sj, tj = slice(0, w - dj), slice(dj, w)
        else:
            sj, tj = slice(-dj, w), slice(0, w + dj)
        ok = free[si, sj] & free[ti, tj]
        if di and dj:
            ok &= free[si, tj] & free[ti, sj]
        us.append(node_of[si, sj][ok])
        vs.append(node_of[ti, tj][ok])
        ls.append(np.full(int(ok.sum()), c * math.hypot(di, dj)))
    return np.concatenate(us), np.concatenate(vs), np.concatenate(ls)


def _dedupe(p: F64, eps: float = 1e-9) -> F64:
    if p.shape[0] < 2:
        return p
    d = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], d > eps])
    return np.asarray(p[keep], dtype=np.float64)


# --------------------------------------------------------------------------------------------------
# Travelling salesman: nearest neighbour + 2-opt with fixed ends
# --------------------------------------------------------------------------------------------------


def _tsp_order(d: F64, start: int, end: int | None) -> list[int]:
    """An open tour over all nodes of the (k, k) distance matrix ``d`` from ``start``.

    ``end`` fixes the last node (it may equal ``start`` for a closed tour); ``None`` leaves it free.
    Nearest neighbour, then 2-opt segment reversals until no move shortens the tour.
    """
    k = d.shape[0]
    big = np.where(np.isfinite(d), d, 1e9)
    # extended matrix: node k is the end (a copy of ``end``, or a free end at zero distance)
    e = np.zeros((k + 1, k + 1))
    e[:k, :k] = big
    if end is not None:
        e[:k, k] = big[:, end]
        e[k, :k] = big[end, :]
        e[k, k] = 0.0
    middle = [x for x in range(k) if x != start and x != end]
    seq = [start]
    left = list(middle)
    while left:
        row = e[seq[-1], left]
        nxt = left.pop(int(np.argmin(row)))
        seq.append(nxt)
    seq.append(k)
    s = np.asarray(seq, dtype=np.intp)
    m = s.size
    if m >= 4:
        ii = np.arange(1, m - 1)
        for _ in range(20 * m):
            i, j = ii[:, None], ii[None, :]
            delta = e[s[i - 1], s[j]] + e[s[i], s[j + 1]] - e[s[i - 1], s[i]] - e[s[j], s[j + 1]]
            delta = np.where(j > i, delta, 0.0)
            flat = int(np.argmin(delta))
            if delta.flat[flat] > -1e-9:
                break
            a, b = divmod(flat, delta.shape[1])
            a, b = a + 1, b + 1
            s[a : b + 1] = s[a : b + 1][::-1]
    out = [int(x) for x in s[:-1]]
    if end is not None:
        out.append(end)
    return out


# --------------------------------------------------------------------------------------------------
# Behaviours
# --------------------------------------------------------------------------------------------------


def _start_and_end(room: _Room, rng: np.random.Generator) -> tuple[_Waypoint | None, _Waypoint | None]:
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


def _other_waypoint(room: _Room, rng: np.random.Generator, node: int) -> _Waypoint:
    """A random free cell other than ``node`` (the component has at least two)."""
    others = np.nonzero(np.arange(room.n_nodes) != node)[0]
    others = others[room.free[room.node_ij[others, 0], room.node_ij[others, 1]]]
    k = int(others[rng.integers(others.size)])
    return _Waypoint(k, room.centre(room.node_ij[k])[0])


def _furniture_loops(room: _Room, rng: np.random.Generator) -> list[list[_Waypoint]]:
    """Four points around the bounding box of each furniture region; loops with a blocked point dropped."""
    labels, k = ndimage.label(room.furniture, structure=np.ones((3, 3), bool))
    if k == 0:
        return []
    loops: list[list[_Waypoint]] = []
    lo, hi = room.params.loop_margin_range_m
    for sl in ndimage.find_objects(labels):
        if sl is None:
            continue
        x0, x1 = room.origin[0] + sl[1].start * room.c, room.origin[0] + sl[1].stop * room.c
        y0, y1 = room.origin[1] + sl[0].start * room.c, room.origin[1] + sl[0].stop * room.c
        m = rng.uniform(lo, hi, (4, 2))
        pts = np.array(
            [
                [x0 - m[0, 0], y0 - m[0, 1]],
                [x1 + m[1, 0], y0 - m[1, 1]],
                [x1 + m[2, 0], y1 + m[2, 1]],
                [x0 - m[3, 0], y1 + m[3, 1]],
            ]
        )
        i, j = room.cell_of(pts)
        inside = np.all(
            (pts >= room.origin) & (pts < room.origin + np.array(room.shape[::-1]) * room.c), axis=1
        )
        if not (inside.all() and room.free[i, j].all()):
            continue
        order = np.roll(np.arange(4), -int(rng.integers(4)))
        if rng.random() < 0.5:
            order = order[::-1]
        loops.append([_Waypoint(int(room.node_of[i[o], j[o]]), pts[o]) for o in order])
    return loops


def _plan_tour(room: _Room, rng: np.random.Generator) -> F64:
    """Stratified samples + furniture loops + doors, in travelling-salesman order (paper Sec. 6)."""
    p = room.params
    ii, jj = room.candidates()
    b = max(1, round(p.block_size_m / room.c))
    oi, oj = rng.integers(0, b, 2)
    block = ((ii + oi) // b) * 10_000 + (jj + oj) // b
    key = rng.exponential(size=ii.size) / np.maximum(room.dist[ii, jj], 1e-9)
    order = np.lexsort((key, block))
    first = np.concatenate([[True], block[order][1:] != block[order][:-1]])
    chosen = order[first]
    samples = [room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True) for q in chosen]
    loops = _furniture_loops(room, rng)
    start, end = _start_and_end(room, rng)
    nodes: list[_Waypoint] = samples + [lp[0] for lp in loops]
    n_plain = len(nodes)
    if start is None:
        if len(nodes) < 2:
            nodes.append(_other_waypoint(room, rng, nodes[0].node))
            n_plain = len(nodes)
        start_idx, end_idx = int(rng.integers(len(nodes))), None
    doors_used: list[_Waypoint] = []
    if start is not None:
        doors_used = [start] + [d for d in room.doors if d is not start and d is not end]
        if end is not None and end is not start:
            doors_used.append(end)
    all_nodes = nodes + doors_used
    k = len(all_nodes)
    room.ensure(False, [w.node for w in nodes] + [w.node for lp in loops for w in lp])
    room.ensure(True, [w.node for w in doors_used])
    dmat = np.empty((k, k))
    targets = np.array([w.node for w in all_nodes])
    for r, w in enumerate(all_nodes):
        dmat[r] = room.dist_row(w.is_door, w.node)[targets]
    dmat = np.minimum(dmat, dmat.T)
    if start is not None:
        start_idx = n_plain
        end_idx = None if end is None else (start_idx if end is start else k - 1)
    order_idx = _tsp_order(dmat, start_idx, end_idx)
    anchors = {id(lp[0]): lp for lp in loops}
    seq: list[_Waypoint] = []
    for q in order_idx:
        w = all_nodes[q]
        seq.append(w)
        lp = anchors.pop(id(w), None)
        if lp is not None:
            seq.extend(lp[1:])
            seq.append(_Waypoint(lp[0].node, lp[0].xy))
    if len(seq) < 2:
        seq.append(seq[0])
    return room.route(seq)


def _plan_visits(room: _Room, rng: np.random.Generator) -> F64:
    """Door -> furniture items and points of interest in random order (sometimes back to the door)."""
    p = room.params
    ii, jj = room.candidates()
    start, end = _start_and_end(room, rng)
    if start is None:
        q = int(room.weighted_choice(ii, jj, rng)[0])
        start = room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True)
    pois: list[_Waypoint] = []
    # free cells next to each furniture region (8-neighbourhood)
    labels, k = ndimage.label(room.furniture, structure=np.ones((3, 3), bool))
    if k and p.visits_n_furniture_max > 0:
        grown = ndimage.grey_dilation(labels, size=(3, 3))
        fi, fj = np.nonzero(room.free & (grown > 0))
        if fi.size:
            lab = grown[fi, fj]
            present = np.unique(lab)
            n_f = int(rng.integers(1, min(p.visits_n_furniture_max, present.size) + 1))
            for lb in rng.permutation(present)[:n_f]:
                sel = np.nonzero(lab == lb)[0]
                q = int(sel[rng.integers(sel.size)])
                pois.append(room.waypoint(int(fi[q]), int(fj[q]), rng, jitter=False))
    n_x = int(rng.integers(p.visits_n_poi_range[0], p.visits_n_poi_range[1] + 1))
    if not pois and n_x < 1:
        n_x = 1
    # points of interest: open floor (weighted by clearance) or the front of a wall
    wall_front = room.free & ~ndimage.binary_erosion(
        room.free | room.furniture, structure=np.ones((3, 3), bool)
    )
    wi, wj = np.nonzero(wall_front)
    for _ in range(n_x):
        if wi.size and rng.random() < 0.5:
            q = int(rng.integers(wi.size))
            pois.append(room.waypoint(int(wi[q]), int(wj[q]), rng, jitter=False))
        else:
            q = int(room.weighted_choice(ii, jj, rng)[0])
            pois.append(room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=True))
    order = rng.permutation(len(pois))
    seq: list[_Waypoint] = [start]
    for n_done, q in enumerate(order):
        if n_done > 0 and rng.random() < p.visits_return_prob:
            seq.append(start)
        seq.append(pois[int(q)])
    if end is not None:
        seq.append(end)
    seq = [
        w
        for n_, w in enumerate(seq)
        if n_ == 0 or w.node != seq[n_ - 1].node or not np.allclose(w.xy, seq[n_ - 1].xy)
    ]
    if len(seq) < 2:
        seq.append(_other_waypoint(room, rng, seq[0].node))
    return room.route(seq)


def _here(room: _Room, xy: F64) -> _Waypoint:
    i, j = room.cell_of(xy)
    return _Waypoint(int(room.node_of[i[0], j[0]]), np.array(xy, dtype=np.float64))


_WANDER_MAX_STEPS = 20_000  # a bound on loop iterations, far above what any room needs (~100-2000)


def _plan_wander(room: _Room, rng: np.random.Generator) -> F64:
    """Momentum random walk steered loosely along geodesic routes to unvisited 1 m blocks."""
    p = room.params
    ii, jj = room.candidates()
    start, end = _start_and_end(room, rng)
    q = int(room.weighted_choice(ii, jj, rng)[0])
    first = room.waypoint(int(ii[q]), int(jj[q]), rng, jitter=False)
    parts: list[F64] = [room.route([start, first]) if start is not None else first.xy[None, :]]
    r_clear = min(float(rng.uniform(*p.wander_clearance_range_m)), 0.99 * room.c)
    pos = first.xy.copy()
    if not room.clear(pos, r_clear)[0]:
        r_clear = 0.45 * room.c  # a cell centre always has this clearance
    # coverage blocks of about 1 m over the candidate cells
    bsz = max(1, round(1.0 / room.c))
    cand_block = (ii // bsz) * 10_000 + jj // bsz
    blocks, inv = np.unique(cand_block, return_inverse=True)
    visited = np.zeros(blocks.size, dtype=bool)
    visited[inv[q]] = True
    target = float(rng.uniform(*p.wander_coverage_range))
    max_len = min(p.wander_max_length_m, 4.0 * blocks.size * bsz * room.c + 10.0)
    ds, chunk = 0.1, 20
    theta = float(rng.uniform(-math.pi, math.pi))
    grad = np.gradient(room.dist)
    grad_i, grad_j = np.asarray(grad[0]), np.asarray(grad[1])
    sigma = p.wander_turn_rad_per_sqrt_m * math.sqrt(ds)
    a = 1.0 - min(p.wander_goal_pull_per_m * ds, 1.0)
    walked = 0.0
    guide: F64 | None = None
    goal: _Waypoint | None = None
    g_k = 0
    bounces = 0

    def mark(pts: F64) -> None:
        ci, cj = room.cell_of(pts)
        cb = (ci // bsz) * 10_000 + cj // bsz
        loc = np.clip(np.searchsorted(blocks, cb), 0, blocks.size - 1)
        visited[loc[blocks[loc] == cb]] = True

    g = q
    steps = 0
    while walked < max_len and visited.mean() < target and steps < _WANDER_MAX_STEPS:
        steps += 1
        if guide is None or goal is None:
            # the goal just reached (or the start) counts as visited even if no step landed in its block
            visited[inv[g]] = True
            todo = np.nonzero(~visited[inv])[0]
            if todo.size == 0:
                break
            g = int(todo[rng.integers(todo.size)])
            goal = room.waypoint(int(ii[g]), int(jj[g]), rng, jitter=True)
            guide = room.route([_here(room, pos), goal])
            g_k, bounces = 1, 0
        while g_k < guide.shape[0] - 1 and np.hypot(*(guide[g_k] - pos)) < 0.5:
            g_k += 1
        if g_k >= guide.shape[0] - 1 and np.hypot(*(guide[-1] - pos)) < 0.5:
            guide = None
            continue
        if bounces >= 4:
            # stuck behind an obstacle or before a narrow passage: walk the route to the goal
            leg = room.route([_here(room, pos), goal])
            parts.append(leg[1:])
            walked += float(np.sum(np.hypot(*np.diff(leg, axis=0).T)))
            mark(leg)
            pos = goal.xy.copy()
            d_last = leg[-1] - leg[-2] if leg.shape[0] > 1 else np.array([1.0, 0.0])
            theta = math.atan2(d_last[1], d_last[0])
            guide = None
            continue
        aim = guide[g_k]
        goal_theta = math.atan2(aim[1] - pos[1], aim[0] - pos[0])
        e0 = (theta - goal_theta + math.pi) % (2 * math.pi) - math.pi
        noise = rng.normal(0.0, sigma, chunk)
        th = goal_theta + lfilter([1.0], [1.0, -a], noise, zi=[a * e0])[0]
        new = pos + np.cumsum(ds * np.stack([np.cos(th), np.sin(th)], axis=1), axis=0)
        ok = room.clear(new, r_clear)
        n_ok = int(np.argmin(ok)) if not ok.all() else chunk
        if n_ok > 0:
            parts.append(new[:n_ok])
            pos = new[n_ok - 1].copy()
            theta = float(th[n_ok - 1])
            walked += n_ok * ds
            mark(new[:n_ok])
        if n_ok < chunk:
            # reflect off the obstacle: mirror the heading about the local distance-map gradient
            bounces += 1
            i0, j0 = room.cell_of(pos)
            gvec = np.array([grad_j[i0[0], j0[0]], grad_i[i0[0], j0[0]]])
            d = np.array([math.cos(theta), math.sin(theta)])
            gn = float(np.hypot(*gvec))
            if gn > 1e-9:
                nrm = gvec / gn
                if d @ nrm < 0:
                    d = d - 2 * (d @ nrm) * nrm
            base = math.atan2(d[1], d[0]) + float(rng.normal(0.0, 0.3))
            cand = base + np.linspace(-math.pi, math.pi, 24, endpoint=False)
            cand = cand[np.argsort(np.abs((cand - base + math.pi) % (2 * math.pi) - math.pi))]
            probe = pos + 2 * ds * np.stack([np.cos(cand), np.sin(cand)], axis=1)
            good = room.clear(probe, r_clear) & room.clear(pos + 0.5 * (probe - pos), r_clear)
            if not good.any():
                bounces = 4
                continue
            theta = float(cand[int(np.argmax(good))])
    if end is not None:
        parts.append(room.route([_here(room, pos), end])[1:])
    return np.concatenate(parts)


_PLANNERS = {"tour": _plan_tour, "visits": _plan_visits, "wander": _plan_wander}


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
    behaviour : ``"tour"`` (paper Sec. 6), ``"visits"`` or ``"wander"``; see the module docstring.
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
    room = _Room(grid, params)
    path = room.smooth(_PLANNERS[behaviour](room, rng))
    if path.shape[0] < 2:
        path = np.concatenate([path, path + 1e-3])
    return path


# --------------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------------


def _ramp(x: F64, length_m: float, floor: float) -> F64:
    if length_m <= 0:
        return np.ones_like(x)
    return np.minimum(1.0, floor + (1.0 - floor) * np.maximum(x, 0.0) / length_m)


def time_path(path_m: F64, rng: np.random.Generator, params: WalkSimParams = WalkSimParams()) -> Walk:
    """A timed walk along a path.

    The speed ``v(s) = v0 (1 + a n(s)) g(s)`` along arc length ``s``: ``v0`` drawn in
    ``speed_range_mps``, ``n`` a slow sum of sinusoids in [-1, 1] with ``a = speed_variation_frac``
    (clipped to the speed range), and ``g`` the slowing factor, the least of: a linear ramp from
    ``min_speed_factor`` to 1 over ``ramp_m`` after the start, before the end and around every pause,
    and ``1 - (1 - min_speed_factor) (turn / pi) ** 1.5`` where ``turn`` is the heading change over
    ``+- turn_window_m``. Pauses (Poisson, ``pause_prob_per_s`` per second walked, each lasting a time
    drawn in ``pause_range_s``) stand still with a small sway. The walk is sampled at a rate drawn in
    ``rate_range_hz``, from ``t = 0``.

    Parameters
    ----------
    path_m : (k, 2) polyline vertices, metres.
    rng : random generator.
    params : simulation parameters.

    Returns
    -------
    Walk with ``t_s`` (n,) from 0 at a constant rate and ``xy_m`` (n, 2) on the path (plus sway).

    Raises
    ------
    InvalidInputError
        If ``path_m`` is not a finite (k, 2) array of positive length.

    Examples
    --------
    >>> p = WalkSimParams(speed_range_mps=(1.0, 1.0), speed_variation_frac=0.0, rate_range_hz=(10.0, 10.0),
    ...                   pause_prob_per_s=0.0, ramp_m=0.0)
    >>> w = time_path(np.array([[0.0, 0.0], [20.0, 0.0]]), np.random.default_rng(0), p)
    >>> round(w.duration_s, 6), w.n_samples
    (20.0, 201)
    """
    p = np.asarray(path_m, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise InvalidInputError(f"path_m has shape {p.shape}, expected (k, 2) with k >= 2")
    if not np.all(np.isfinite(p)):
        raise InvalidInputError("path_m contains NaN or inf")
    p = _dedupe(p)
    if p.shape[0] < 2:
        raise InvalidInputError("path_m has zero length; a walk needs to move")
    seg = np.hypot(*np.diff(p, axis=0).T)
    s_v = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s_v[-1])
    f0 = params.min_speed_factor
    n_s = max(3, math.ceil(total / 0.05) + 1)
    s = np.linspace(0.0, total, n_s)
    x, y = np.interp(s, s_v, p[:, 0]), np.interp(s, s_v, p[:, 1])
    # heading change over a window -> slowing at turns
    hd = np.unwrap(np.arctan2(np.diff(y), np.diff(x)))
    s_mid = 0.5 * (s[:-1] + s[1:])
    w = params.turn_window_m
    turn = np.abs(np.interp(s + w, s_mid, hd) - np.interp(s - w, s_mid, hd))
    g = 1.0 - (1.0 - f0) * np.clip(turn / math.pi, 0.0, 1.0) ** 1.5
    g = np.minimum(g, np.minimum(_ramp(s, params.ramp_m, f0), _ramp(total - s, params.ramp_m, f0)))
    # base speed with slow variation
    lo, hi = params.speed_range_mps
    v0 = float(rng.uniform(lo, hi))
    lam = rng.uniform(*params.speed_wavelength_range_m, 3)
    ph = rng.uniform(0.0, 2 * math.pi, 3)
    amp = rng.uniform(0.5, 1.0, 3)
    wave = (amp[:, None] * np.sin(2 * math.pi * s[None, :] / lam[:, None] + ph[:, None])).sum(0) / amp.sum()
    v_base = np.clip(v0 * (1.0 + params.speed_variation_frac * wave), lo, hi)
    # pauses, drawn uniformly in walking time
    inv_v = 1.0 / (v_base * g)
    t1 = np.concatenate([[0.0], np.cumsum(np.diff(s) * 0.5 * (inv_v[:-1] + inv_v[1:]))])
    n_p = int(rng.poisson(params.pause_prob_per_s * t1[-1]))
    t_p = np.sort(rng.uniform(0.05 * t1[-1], 0.95 * t1[-1], n_p))
    s_p = np.interp(t_p, t1, s)
    dwell = rng.uniform(*params.pause_range_s, n_p)
    s_all = np.union1d(s, s_p)
    g_all = np.interp(s_all, s, g)
    vb_all = np.interp(s_all, s, v_base)
    if n_p:
        gap = np.min(np.abs(s_all[:, None] - s_p[None, :]), axis=1)
        g_all = np.minimum(g_all, _ramp(gap, params.ramp_m, f0))
    inv_v = 1.0 / (vb_all * g_all)
    t_move = np.concatenate([[0.0], np.cumsum(np.diff(s_all) * 0.5 * (inv_v[:-1] + inv_v[1:]))])
    ip = np.searchsorted(s_all, s_p)
    s_k = np.insert(s_all, ip + 1, s_all[ip])
    t_k = np.insert(t_move, ip + 1, t_move[ip])
    shift = np.zeros_like(t_k)
    dup = ip + 1 + np.arange(n_p)
    np.add.at(shift, dup, dwell)
    t_k = t_k + np.cumsum(shift)
    pause_start = t_k[dup - 1] if n_p else np.zeros(0)
    duration = float(t_k[-1])
    rate = float(rng.uniform(*params.rate_range_hz))
    n = math.floor(duration * rate + 1e-9) + 1
    t = np.arange(n) / rate if n >= 2 else np.array([0.0, duration])
    s_n = np.interp(t, t_k, s_k)
    xy = np.stack([np.interp(s_n, s_v, p[:, 0]), np.interp(s_n, s_v, p[:, 1])], axis=1)
    if n_p and params.sway_amplitude_m > 0:
        for t0, d in zip(pause_start, dwell, strict=True):
            sel = (t > t0) & (t < t0 + d)
            if not sel.any():
                continue
            tau = t[sel] - t0
            a = params.sway_amplitude_m * rng.uniform(0.5, 1.0)
            f = rng.uniform(0.2, 0.8, 2)
            phi = rng.uniform(0.0, 2 * math.pi, 2)
            taper = np.sin(math.pi * tau / d)
            xy[sel] += a * taper[:, None] * np.sin(2 * math.pi * f[None, :] * tau[:, None] + phi[None, :])
    return Walk(t, xy)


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
        names = list(params.behaviour_probs)
        w = np.array([params.behaviour_probs[k] for k in names], dtype=np.float64)
        behaviour = cast(Behaviour, names[int(rng.choice(len(names), p=w / w.sum()))])
    path = plan_path(grid, rng, behaviour, params)
    return time_path(path, rng, params)


# --------------------------------------------------------------------------------------------------
# Odometry error
# --------------------------------------------------------------------------------------------------


def _ar1(rng: np.random.Generator, n: int, std: float, corr_s: float, dt: float) -> F64:
    """(n, 2) stationary first-order Gauss-Markov noise."""
    if std <= 0 or n == 0:
        return np.zeros((n, 2))
    if corr_s <= 0:
        return rng.normal(0.0, std, (n, 2))
    a = math.exp(-dt / corr_s)
    x = rng.normal(0.0, std * math.sqrt(1 - a * a), (n, 2))
    y0 = rng.normal(0.0, std, 2)
    out = np.empty((n, 2))
    for k in range(2):
        out[:, k] = lfilter([1.0], [1.0, -a], x[:, k], zi=[a * y0[k]])[0]
    return out


def apply_odometry_error(
    walk: Walk, rng: np.random.Generator, params: OdometryErrorParams = OdometryErrorParams()
) -> Walk:
    """A "measured-like" copy of a walk: still periods, heading drift, scale error, position noise.

    The walk is extended by standing still (with hand jitter) for a time drawn in
    ``still_start_range_s`` before and ``still_end_range_s`` after, at the walk's median sampling
    interval. Every displacement ``d_k`` of the extended walk becomes ``(1 + e) R(psi(t_k)) d_k`` with
    ``psi(t) = b t + sigma W(t)`` (``t`` from the first sample, at the middle of the step), and the
    result is integrated from the first position. Finally a correlated position noise is added.

    For a straight walk at constant speed with ``sigma = e = 0`` and no still periods, the final
    heading turns by ``b T`` and the end point, seen from the start, by ``b T / 2``.

    Parameters
    ----------
    walk : the true walk.
    rng : random generator.
    params : error parameters.

    Returns
    -------
    Walk starting at ``walk.t_s[0]``, with ``round(still / dt)`` extra samples at each end.
    """
    t = walk.t_s
    xy = walk.xy_m
    dt = float(np.median(np.diff(t)))
    n0 = round(float(rng.uniform(*params.still_start_range_s)) / dt)
    n1 = round(float(rng.uniform(*params.still_end_range_s)) / dt)
    t_ext = np.concatenate(
        [t[0] + dt * np.arange(n0), t + n0 * dt, t[-1] + n0 * dt + dt * np.arange(1, n1 + 1)]
    )
    xy_ext = np.concatenate([np.repeat(xy[:1], n0, axis=0), xy, np.repeat(xy[-1:], n1, axis=0)])
    if params.jitter_std_m > 0:
        taper_n = max(1, round(0.5 / dt))
        if n0:
            w0 = np.minimum(1.0, (n0 - np.arange(n0)) / taper_n)
            xy_ext[:n0] += w0[:, None] * _ar1(rng, n0, params.jitter_std_m, 0.3, dt)
        if n1:
            w1 = np.minimum(1.0, np.arange(1, n1 + 1) / taper_n)
            xy_ext[-n1:] += w1[:, None] * _ar1(rng, n1, params.jitter_std_m, 0.3, dt)
    d = np.diff(xy_ext, axis=0)
    tau = 0.5 * (t_ext[:-1] + t_ext[1:]) - t_ext[0]
    b = float(rng.uniform(*params.heading_bias_range_rad_per_s))
    psi = b * tau
    if params.heading_rw_rad_per_sqrt_s > 0:
        dtau = np.diff(np.concatenate([[0.0], tau]))
        psi = (
            psi + np.cumsum(rng.normal(0.0, 1.0, tau.size) * np.sqrt(dtau)) * params.heading_rw_rad_per_sqrt_s
        )
    scale = 1.0 + float(rng.uniform(*params.scale_error_range))
    cs, sn = np.cos(psi), np.sin(psi)
    d_err = scale * np.stack([cs * d[:, 0] - sn * d[:, 1], sn * d[:, 0] + cs * d[:, 1]], axis=1)
    out = xy_ext[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(d_err, axis=0)])
    out += _ar1(rng, out.shape[0], params.noise_std_m, params.noise_corr_time_s, dt)
    return Walk(t_ext, out)
