"""Walk simulation (paper Sec. 6): invariants on hand-made rooms and closed-form timing."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import make_grid
from w2m_core.synth.walks import (
    BEHAVIOURS,
    Behaviour,
    OdometryErrorParams,
    WalkSimParams,
    apply_odometry_error,
    plan_path,
    simulate_walk,
    time_path,
)
from w2m_core.types import Cell, FloorPlanGrid, Walk

N = 64
C = 0.25
SEEDS = (0, 1, 2)


# ---- hand-made rooms -------------------------------------------------------------------------------


def rect_room() -> FloorPlanGrid:
    """A 4 x 3.75 m rectangle (15 m2) with one 0.75 m door in its bottom wall."""
    cells = np.zeros((N, N), np.uint8)
    cells[20:35, 20:36] = Cell.IN
    door_h = np.zeros((N + 1, N), bool)
    door_h[20, 26:29] = True
    return make_grid(cells, door_h=door_h)


def l_room() -> FloorPlanGrid:
    """An L: a 2.5 x 5 m leg plus a 3.5 x 2.5 m foot; no doors."""
    cells = np.zeros((N, N), np.uint8)
    cells[10:30, 10:20] = Cell.IN
    cells[10:20, 20:34] = Cell.IN
    return make_grid(cells)


def furniture_room() -> FloorPlanGrid:
    """A 7 x 6 m room with a 1.5 x 1.5 m island in the middle and two doors (bottom and right)."""
    cells = np.zeros((N, N), np.uint8)
    cells[10:34, 10:38] = Cell.IN
    cells[19:25, 21:27] = Cell.FURN
    door_h = np.zeros((N + 1, N), bool)
    door_h[10, 14:17] = True
    door_v = np.zeros((N, N + 1), bool)
    door_v[28:31, 38] = True
    return make_grid(cells, door_h=door_h, door_v=door_v)


ROOMS = {"rect": rect_room, "L": l_room, "furniture": furniture_room}

# inside cell (row, col) in front of the middle segment of every door
DOOR_CELLS = {"rect": [(20, 27)], "L": [], "furniture": [(10, 15), (29, 37)]}
ISLAND_CENTRE_M = np.array([24 * C, 22 * C])  # columns 21..26, rows 19..24


def centre_m(ij: tuple[int, int]) -> NDArray[np.float64]:
    return np.array([(ij[1] + 0.5) * C, (ij[0] + 0.5) * C])


def distance_to_free_m(grid: FloorPlanGrid, xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from each point to the nearest free cell (0 inside one); looks at the 3 x 3 cells around."""
    n, c = grid.n_cells, grid.cell_size_m
    i = np.floor(xy[:, 1] / c).astype(int)
    j = np.floor(xy[:, 0] / c).astype(int)
    best = np.full(len(xy), np.inf)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            ii, jj = np.clip(i + di, 0, n - 1), np.clip(j + dj, 0, n - 1)
            dx = np.maximum(0.0, np.abs(xy[:, 0] - (jj + 0.5) * c) - c / 2)
            dy = np.maximum(0.0, np.abs(xy[:, 1] - (ii + 0.5) * c) - c / 2)
            best = np.minimum(best, np.where(grid.free[ii, jj], np.hypot(dx, dy), np.inf))
    return best


def speeds(walk: Walk) -> NDArray[np.float64]:
    return np.asarray(np.hypot(*np.diff(walk.xy_m, axis=0).T) / np.diff(walk.t_s), dtype=np.float64)


_WALKS: dict[tuple[str, str, int], Walk] = {}


def walk_for(room: str, behaviour: Behaviour, seed: int) -> Walk:
    key = (room, behaviour, seed)
    if key not in _WALKS:
        _WALKS[key] = simulate_walk(ROOMS[room](), np.random.default_rng(seed), behaviour)
    return _WALKS[key]


CASES = [(r, b, s) for r in ROOMS for b in BEHAVIOURS for s in SEEDS]


# ---- invariants of simulated walks -----------------------------------------------------------------


@pytest.mark.parametrize(("room", "behaviour", "seed"), CASES)
def test_walk_stays_in_free_space(room: str, behaviour: Behaviour, seed: int) -> None:
    walk = walk_for(room, behaviour, seed)
    d = distance_to_free_m(ROOMS[room](), walk.xy_m)
    assert d.max() <= 0.03, f"a sample is {d.max():.3f} m outside the free space"


@pytest.mark.parametrize(("room", "behaviour", "seed"), CASES)
def test_speed_and_rate_in_range(room: str, behaviour: Behaviour, seed: int) -> None:
    p = WalkSimParams()
    walk = walk_for(room, behaviour, seed)
    dt = np.diff(walk.t_s)
    rate = 1.0 / float(np.median(dt))
    assert p.rate_range_hz[0] - 1e-6 <= rate <= p.rate_range_hz[1] + 1e-6
    assert np.allclose(dt, dt[0])
    v = speeds(walk)
    moving = v > 0.15  # pauses sway at a few cm/s
    assert moving.mean() > 0.5
    assert v[moving].max() <= p.speed_range_mps[1] + 1e-6
    slowest = p.min_speed_factor * p.speed_range_mps[0]
    # chords across sharp reversals are shorter than the arc, so allow a few slower intervals
    assert np.quantile(v[moving], 0.03) >= slowest - 1e-6


@pytest.mark.parametrize(("room", "behaviour"), [(r, b) for r in ROOMS for b in BEHAVIOURS])
def test_same_seed_same_walk(room: str, behaviour: Behaviour) -> None:
    a = simulate_walk(ROOMS[room](), np.random.default_rng(7), behaviour)
    b = simulate_walk(ROOMS[room](), np.random.default_rng(7), behaviour)
    c = simulate_walk(ROOMS[room](), np.random.default_rng(8), behaviour)
    assert np.array_equal(a.t_s, b.t_s) and np.array_equal(a.xy_m, b.xy_m)
    assert a.n_samples != c.n_samples or not np.array_equal(a.xy_m, c.xy_m)


@pytest.mark.parametrize(("room", "seed"), [(r, s) for r in ("rect", "furniture") for s in (*SEEDS, 3, 4)])
def test_tour_reaches_every_door_and_starts_at_one(room: str, seed: int) -> None:
    walk = walk_for(room, "tour", seed)
    doors = [centre_m(ij) for ij in DOOR_CELLS[room]]
    for door in doors:
        assert np.hypot(*(walk.xy_m - door).T).min() <= 0.35, f"the tour misses the door at {door}"
    assert min(np.hypot(*(walk.xy_m[0] - d)) for d in doors) <= 0.35


@pytest.mark.parametrize("behaviour", ["visits", "wander"])
def test_other_behaviours_start_at_a_door(behaviour: Behaviour) -> None:
    for seed in SEEDS:
        walk = walk_for("furniture", behaviour, seed)
        doors = [centre_m(ij) for ij in DOOR_CELLS["furniture"]]
        assert min(np.hypot(*(walk.xy_m[0] - d)) for d in doors) <= 0.35


@pytest.mark.parametrize("seed", [*SEEDS, 3, 4])
def test_tour_loops_around_the_island(seed: int) -> None:
    # the island's bounding box plus any margin up to 0.8 m stays inside the room, so no loop is dropped
    walk = walk_for("furniture", "tour", seed)
    rel = walk.xy_m - ISLAND_CENTRE_M
    swept = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    assert swept.max() - swept.min() >= 1.9 * math.pi


def test_no_loop_around_furniture_against_a_wall() -> None:
    # furniture touching the wall: two loop points fall outside, the loop is dropped
    cells = np.zeros((N, N), np.uint8)
    cells[10:30, 10:30] = Cell.IN
    cells[10:16, 16:22] = Cell.FURN
    grid = make_grid(cells)
    centre = np.array([19 * C, 13 * C])
    for seed in SEEDS:
        path = plan_path(grid, np.random.default_rng(seed), "tour")
        rel = path - centre
        swept = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
        assert swept.max() - swept.min() < 1.5 * math.pi


def test_plan_path_is_a_polyline_in_the_grid_frame() -> None:
    grid = rect_room()
    path = plan_path(grid, np.random.default_rng(0), "tour")
    assert path.ndim == 2 and path.shape[1] == 2 and path.dtype == np.float64
    assert np.all(np.hypot(*np.diff(path, axis=0).T) > 0)
    assert distance_to_free_m(grid, path).max() == 0.0
    # the room spans x in [5, 9], y in [5, 8.75]
    assert path[:, 0].min() >= 5.0 and path[:, 0].max() <= 9.0
    assert path[:, 1].min() >= 5.0 and path[:, 1].max() <= 8.75


def test_tour_keeps_off_the_walls_between_samples() -> None:
    # sampled points and routes live in the free space shrunk by one cell; only the door approach
    # comes closer to the walls than about a cell
    grid = l_room()  # no doors
    for seed in SEEDS:
        path = plan_path(grid, np.random.default_rng(seed), "tour")
        x, y = path[:, 0], path[:, 1]
        to_wall = np.minimum.reduce([x - 2.5, y - 2.5, 8.5 - x, np.where(x <= 5.0, 7.5, 5.0) - y])
        assert to_wall.min() >= 0.2


def test_simulate_walk_draws_a_behaviour() -> None:
    grid = furniture_room()
    only = WalkSimParams(behaviour_probs={"visits": 1.0})
    rng = np.random.default_rng(3)
    w = simulate_walk(grid, rng, None, only)
    rng2 = np.random.default_rng(3)
    rng2.choice(1, p=[1.0])
    w2 = time_path(plan_path(grid, rng2, "visits", only), rng2, only)
    assert np.array_equal(w.xy_m, w2.xy_m)
    for seed in range(4):
        simulate_walk(grid, np.random.default_rng(seed))


# ---- timing ----------------------------------------------------------------------------------------


def fixed(**kw: object) -> WalkSimParams:
    base: dict[str, object] = {
        "speed_range_mps": (1.0, 1.0),
        "speed_variation_frac": 0.0,
        "rate_range_hz": (20.0, 20.0),
        "pause_prob_per_s": 0.0,
        "ramp_m": 0.0,
    }
    base.update(kw)
    return WalkSimParams(**base)  # type: ignore[arg-type]


STRAIGHT_20 = np.array([[0.0, 0.0], [20.0, 0.0]])


def test_time_path_straight_line_closed_form() -> None:
    w = time_path(STRAIGHT_20, np.random.default_rng(0), fixed())
    assert w.n_samples == 401
    assert w.duration_s == pytest.approx(20.0)
    assert np.allclose(w.xy_m[:, 0], w.t_s * 1.0)
    assert np.allclose(w.xy_m[:, 1], 0.0)


def test_time_path_with_ramps_closed_form() -> None:
    # speed factor rises linearly from f0 to 1 over R at both ends:
    # T = (L - 2R) / v + 2 R ln(1 / f0) / (v (1 - f0))
    f0, r, v = 0.4, 0.5, 1.0
    w = time_path(STRAIGHT_20, np.random.default_rng(0), fixed(ramp_m=r, min_speed_factor=f0))
    expected = (20.0 - 2 * r) / v + 2 * r * math.log(1 / f0) / (v * (1 - f0))
    assert w.duration_s == pytest.approx(expected, abs=1.0 / 20.0 + 1e-3)
    assert w.xy_m[-1, 0] == pytest.approx(20.0, abs=0.03)


def test_time_path_pauses_add_their_duration() -> None:
    p = fixed(pause_prob_per_s=0.2, pause_range_s=(2.0, 2.0), sway_amplitude_m=0.0)
    w = time_path(STRAIGHT_20, np.random.default_rng(1), p)
    extra = w.duration_s - 20.0
    n_pauses = round(extra / 2.0)
    assert n_pauses >= 1
    assert extra == pytest.approx(2.0 * n_pauses, abs=0.06)
    v = speeds(w)
    assert v.max() <= 1.0 + 1e-9
    assert np.sum(v < 1e-9) >= n_pauses * 2.0 * 20 - 2 * n_pauses  # samples standing still


def test_time_path_slows_at_sharp_turns() -> None:
    # out 5 m and straight back: the walker slows to about min_speed_factor at the reversal
    p = fixed()
    path = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 0.0]])
    w = time_path(path, np.random.default_rng(0), p)
    assert w.duration_s > 10.0 + 0.2
    v = speeds(w)
    tip = np.argmax(w.xy_m[:, 0])
    assert v[tip - 2 : tip + 2].min() < 0.6
    assert v[: tip // 2].min() == pytest.approx(1.0)


@pytest.mark.parametrize(
    "bad",
    [np.zeros((1, 2)), np.zeros((3, 3)), np.zeros((4, 2)), np.array([[0.0, 0.0], [np.nan, 1.0]])],
)
def test_time_path_rejects_bad_paths(bad: NDArray[np.float64]) -> None:
    with pytest.raises(InvalidInputError):
        time_path(bad, np.random.default_rng(0))


# ---- odometry error --------------------------------------------------------------------------------


def straight_walk(length_m: float = 20.0, speed_mps: float = 1.0, rate_hz: float = 50.0) -> Walk:
    t = np.arange(0.0, length_m / speed_mps + 1e-9, 1.0 / rate_hz)
    return Walk(t, np.c_[t * speed_mps, np.zeros_like(t)])


NO_ERROR = OdometryErrorParams(
    heading_bias_range_rad_per_s=(0.0, 0.0),
    heading_rw_rad_per_sqrt_s=0.0,
    scale_error_range=(0.0, 0.0),
    noise_std_m=0.0,
    still_start_range_s=(0.0, 0.0),
    still_end_range_s=(0.0, 0.0),
    jitter_std_m=0.0,
)
ZERO = replace(NO_ERROR, still_start_range_s=(2.0, 2.0), still_end_range_s=(3.0, 3.0))


def test_zero_error_keeps_the_geometry_and_adds_still_periods() -> None:
    walk = simulate_walk(furniture_room(), np.random.default_rng(0), "tour")
    dt = float(np.median(np.diff(walk.t_s)))
    n0, n1 = round(2.0 / dt), round(3.0 / dt)
    out = apply_odometry_error(walk, np.random.default_rng(0), ZERO)
    assert out.n_samples == walk.n_samples + n0 + n1
    assert np.allclose(out.xy_m[n0 : n0 + walk.n_samples], walk.xy_m, atol=1e-9)
    assert np.allclose(out.xy_m[:n0], walk.xy_m[0]) and np.allclose(out.xy_m[-n1:], walk.xy_m[-1])
    assert out.t_s[0] == walk.t_s[0]
    assert np.allclose(out.t_s[n0 : n0 + walk.n_samples], walk.t_s + n0 * dt)


def test_pure_heading_bias_rotates_a_straight_walk() -> None:
    # psi(t) = b t: the final heading turns by b T, the end point (seen from the start) by b T / 2,
    # and the end point lies at 2 v sin(b T / 2) / b from the start
    b, v, length = 0.01, 1.0, 20.0
    p = replace(NO_ERROR, heading_bias_range_rad_per_s=(b, b))
    out = apply_odometry_error(straight_walk(length, v), np.random.default_rng(0), p)
    duration = length / v
    end = out.xy_m[-1]
    assert math.atan2(end[1], end[0]) == pytest.approx(b * duration / 2, abs=1e-3)
    assert np.hypot(*end) == pytest.approx(2 * v * math.sin(b * duration / 2) / b, abs=1e-3)
    last = out.xy_m[-1] - out.xy_m[-2]
    assert math.atan2(last[1], last[0]) == pytest.approx(b * duration, abs=1e-3)


def test_scale_error_stretches_the_walk() -> None:
    p = replace(NO_ERROR, scale_error_range=(0.05, 0.05))
    out = apply_odometry_error(straight_walk(), np.random.default_rng(0), p)
    assert out.xy_m[-1, 0] == pytest.approx(21.0)


def test_default_error_is_measured_like() -> None:
    walk = simulate_walk(furniture_room(), np.random.default_rng(2), "tour")
    out = apply_odometry_error(walk, np.random.default_rng(2))
    p = OdometryErrorParams()
    extra_s = out.duration_s - walk.duration_s
    assert p.still_start_range_s[0] + p.still_end_range_s[0] - 0.1 <= extra_s
    assert extra_s <= p.still_start_range_s[1] + p.still_end_range_s[1] + 0.1
    # still at the start: the first second moves by a few centimetres at most
    first = out.t_s <= out.t_s[0] + 0.9
    assert np.ptp(out.xy_m[first], axis=0).max() < 0.2
    # the error is small but not zero
    moved = np.hypot(*(out.xy_m[-1] - walk.xy_m[-1]))
    assert 0.0 < moved < 0.1 * walk.length_m + 0.5


# ---- bad input -------------------------------------------------------------------------------------


def test_no_interior_raises() -> None:
    with pytest.raises(InvalidInputError, match="no interior"):
        simulate_walk(make_grid(np.zeros((N, N), np.uint8)), np.random.default_rng(0))


def test_no_free_space_raises() -> None:
    cells = np.zeros((N, N), np.uint8)
    cells[10:20, 10:20] = Cell.FURN
    with pytest.raises(InvalidInputError, match="no free cell"):
        simulate_walk(make_grid(cells), np.random.default_rng(0))


def test_single_free_cell_raises() -> None:
    cells = np.zeros((N, N), np.uint8)
    cells[10:13, 10:13] = Cell.FURN
    cells[11, 11] = Cell.IN
    with pytest.raises(InvalidInputError, match="room to move"):
        plan_path(make_grid(cells), np.random.default_rng(0))


def test_tiny_room_still_walks() -> None:
    cells = np.zeros((N, N), np.uint8)
    cells[10:12, 10:13] = Cell.IN  # 0.5 x 0.75 m: nothing survives the wall buffer
    grid = make_grid(cells)
    for b in BEHAVIOURS:
        w = simulate_walk(grid, np.random.default_rng(0), b)
        assert distance_to_free_m(grid, w.xy_m).max() <= 0.03


def test_unknown_behaviour_raises() -> None:
    with pytest.raises(InvalidInputError, match="behaviour"):
        plan_path(rect_room(), np.random.default_rng(0), "run")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kw",
    [
        {"speed_range_mps": (1.4, 0.7)},
        {"speed_range_mps": (0.0, 1.0)},
        {"rate_range_hz": (0.0, 10.0)},
        {"behaviour_probs": {"run": 1.0}},
        {"behaviour_probs": {"tour": 0.0}},
        {"min_speed_factor": 0.0},
    ],
)
def test_bad_params_raise(kw: dict[str, object]) -> None:
    with pytest.raises(InvalidInputError):
        WalkSimParams(**kw)  # type: ignore[arg-type]


def test_params_are_hashable_and_read_only() -> None:
    p = WalkSimParams()
    assert hash(p) == hash(WalkSimParams())
    assert dict(p.behaviour_probs) == {"tour": 0.6, "visits": 0.25, "wander": 0.15}
    with pytest.raises(TypeError):
        p.behaviour_probs["tour"] = 1.0  # type: ignore[index]
    with pytest.raises(InvalidInputError):
        OdometryErrorParams(noise_std_m=-1.0)


def test_wander_terminates_on_the_room_that_once_hung() -> None:
    # complex sample 9562 of seed 0: a reached goal whose 1 m block no step landed in was never marked
    # visited, so the wander loop chose it again forever.
    from w2m_core.synth.dataset import SampleSpec, make_sample

    s = make_sample(9562, SampleSpec(seed=0))
    assert s.walks[0].n_samples > 10
