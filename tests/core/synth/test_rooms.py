"""Synthetic room generator: shapes, doors, furniture, family statistics, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage
from shapely.geometry import Polygon, box

from w2m_core.errors import EmptyGeometryError, InvalidInputError
from w2m_core.grid import footprint_polygon, make_grid
from w2m_core.params import GridParams
from w2m_core.synth.real_footprints import DEFAULT_ILC_ROOT, load_ilc_footprints
from w2m_core.synth.rooms import (
    ROOM_SHAPES,
    RoomGenParams,
    furnish_footprint,
    generate_room,
    generate_shape,
    room_mask_is_valid,
    room_stats,
    shortest_side_cells,
)
from w2m_core.types import Cell, FloorPlanGrid, Seg

N_ROOMS = 200
CROSS = ndimage.generate_binary_structure(2, 1)
PARAMS = RoomGenParams()
HAND_MADE_FOOTPRINTS = [
    box(3.1, 7.3, 7.1, 10.3),  # 4 m x 3 m, at an odd position
    Polygon([(0, 0), (5, 0), (5, 2), (2, 2), (2, 4.5), (0, 4.5)]),  # an L
    Polygon([(10, 10), (16, 10), (16, 15), (14, 15), (14, 12), (12, 12), (12, 15), (10, 15)]),  # a U
]


# ------------------------------------------------------------------------------------------------
# Independent checks (written against the grid conventions, not the generator's internals)
# ------------------------------------------------------------------------------------------------


def runs(a: np.ndarray) -> list[tuple[int, int, int]]:
    """(row, start, stop) of every maximal run of True along axis 1."""
    out = []
    for r, row in enumerate(np.asarray(a, dtype=bool)):
        padded = np.concatenate([[0], row.astype(np.int8), [0]])
        d = np.diff(padded)
        out += [
            (r, int(s), int(e)) for s, e in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True)
        ]
    return out


def walls(interior: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rows = np.pad(interior, ((1, 1), (0, 0)))
    cols = np.pad(interior, ((0, 0), (1, 1)))
    return rows[:-1] != rows[1:], cols[:, :-1] != cols[:, 1:]


def doors_of(grid: FloorPlanGrid) -> list[tuple[str, int, int, int, int]]:
    """(orientation, line, start, stop, inward) per door run; inward = +1 if the interior is above / right."""
    interior = grid.interior
    n = grid.n_cells
    out = []
    for line, s, e in runs(grid.door_h):
        above = line < n and interior[line, s]
        out.append(("h", line, s, e, 1 if above else -1))
    for line, s, e in runs(grid.door_v.T):
        right = line < n and interior[s, line]
        out.append(("v", line, s, e, 1 if right else -1))
    return out


def clearance_mask(grid: FloorPlanGrid, depth_cells: int = 4) -> np.ndarray:
    n = grid.n_cells
    m = np.zeros((n, n), dtype=bool)
    for o, line, s, e, inward in doors_of(grid):
        near = (line, line + depth_cells) if inward > 0 else (line - depth_cells, line)
        a, b = max(0, near[0]), min(n, near[1])
        if o == "h":
            m[a:b, s:e] = True
        else:
            m[s:e, a:b] = True
    return m & grid.interior


def check_room(grid: FloorPlanGrid, frac_range: tuple[float, float], min_side_cells: int = 4) -> None:
    n = grid.n_cells
    interior = grid.interior
    assert interior.any()
    # One piece, no holes, inside the margin.
    assert ndimage.label(interior, structure=CROSS)[1] == 1
    assert np.array_equal(ndimage.binary_fill_holes(interior), interior)
    rows, cols = np.flatnonzero(interior.any(1)), np.flatnonzero(interior.any(0))
    assert rows[0] >= 2 and cols[0] >= 2 and rows[-1] < n - 2 and cols[-1] < n - 2
    # Every side >= 1 m: polygon edges, and row / column runs.
    poly = footprint_polygon(grid)
    xy = np.asarray(poly.exterior.coords)
    edge = np.diff(xy, axis=0)
    assert np.all((np.abs(edge[:, 0]) < 1e-9) | (np.abs(edge[:, 1]) < 1e-9)), "non-Manhattan edge"
    assert np.hypot(edge[:, 0], edge[:, 1]).min() >= min_side_cells * grid.cell_size_m - 1e-9
    assert min(e - s for _, s, e in runs(interior)) >= min_side_cells
    assert min(e - s for _, s, e in runs(interior.T)) >= min_side_cells
    # Walls exactly on the boundary, doors only on walls.
    wall_h, wall_v = walls(interior)
    assert np.array_equal(grid.seg_h != Seg.NONE, wall_h)
    assert np.array_equal(grid.seg_v != Seg.NONE, wall_v)
    doors = doors_of(grid)
    assert 1 <= len(doors) <= 3
    # Straight doors: no vertex shared by a horizontal and a vertical door segment.
    dh, dv = grid.door_h, grid.door_v
    h_touch = np.zeros((n + 1, n + 1), bool)
    h_touch[:, :-1] |= dh
    h_touch[:, 1:] |= dh
    v_touch = np.zeros((n + 1, n + 1), bool)
    v_touch[:-1, :] |= dv
    v_touch[1:, :] |= dv
    assert not np.any(h_touch & v_touch)
    for o, line, s, e, inward in doors:
        assert 3 <= e - s <= 5, f"door of {e - s} segments"
        # Away from corners: the same straight wall goes on one segment beyond each end.
        inside = line if inward > 0 else line - 1
        outside = line - 1 if inward > 0 else line
        for k in (s - 1, e):
            if o == "h":
                assert grid.seg_h[line, k] == Seg.WALL
                assert interior[inside, k] and not interior[outside, k]
            else:
                assert grid.seg_v[k, line] == Seg.WALL
                assert interior[k, inside] and not interior[k, outside]
    # Furniture: inside, never in front of a door, in the family's range.
    furn = grid.furniture
    assert not np.any(furn & clearance_mask(grid))
    frac = furn.sum() / interior.sum()
    assert frac_range[0] - 1e-9 <= frac <= frac_range[1] + 1e-9
    # Free space: one 4-connected piece that holds every door's inside cells.
    free = grid.free
    assert ndimage.label(free, structure=CROSS)[1] == 1
    for o, line, s, e, inward in doors:
        inside = line if inward > 0 else line - 1
        cells = free[inside, s:e] if o == "h" else free[s:e, inside]
        assert cells.all()


# ------------------------------------------------------------------------------------------------
# Shapes
# ------------------------------------------------------------------------------------------------


def n_vertices(mask: np.ndarray) -> int:
    side = max(mask.shape) + 2
    cells = np.zeros((side, side), np.uint8)
    cells[1 : 1 + mask.shape[0], 1 : 1 + mask.shape[1]] = mask
    g = make_grid(cells)
    return len(footprint_polygon(g).exterior.coords) - 1


@pytest.mark.parametrize(
    ("shape", "vertices"),
    [("rect", {4}), ("L", {6}), ("T", {8}), ("U", {8}), ("Z", {8}), ("notch", {8}), ("closet", {6, 8})],
)
def test_generate_shape_valid(shape: str, vertices: set[int]) -> None:
    rng = np.random.default_rng(7)
    for _ in range(30):
        w, h = int(rng.integers(12, 30)), int(rng.integers(9, 30))
        m = generate_shape(rng, shape, w, h)  # type: ignore[arg-type]
        assert m.shape == (h, w)
        assert m[0].any() and m[-1].any() and m[:, 0].any() and m[:, -1].any()
        assert room_mask_is_valid(m, 4)
        assert shortest_side_cells(m) >= 4
        assert n_vertices(m) in vertices


def test_rect_is_full_box() -> None:
    m = generate_shape(np.random.default_rng(0), "rect", 6, 5)
    assert m.shape == (5, 6) and m.all()


def test_shape_box_too_small() -> None:
    with pytest.raises(InvalidInputError, match="too small"):
        generate_shape(np.random.default_rng(0), "U", 8, 8)
    with pytest.raises(InvalidInputError):
        generate_shape(np.random.default_rng(0), "hexagon", 20, 20)  # type: ignore[arg-type]


def test_shortest_side_known_answers() -> None:
    m = np.ones((6, 8), bool)
    assert shortest_side_cells(m) == 6
    m[3:, 4:] = False  # L with a 3-cell arm
    assert shortest_side_cells(m) == 3
    assert shortest_side_cells(np.zeros((3, 3), bool)) == 0
    assert not room_mask_is_valid(m, 4)
    diag = np.zeros((8, 8), bool)
    diag[:4, :4] = diag[4:, 4:] = True  # two squares touching at a corner
    assert not room_mask_is_valid(diag, 4)
    ring = np.ones((12, 12), bool)
    ring[4:8, 4:8] = False
    assert not room_mask_is_valid(ring, 4)  # a hole


@pytest.mark.parametrize("shape", ROOM_SHAPES)
def test_generate_room_forced_shape(shape: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(5):
        g = generate_room(rng, "complex", shape=shape)  # type: ignore[arg-type]
        check_room(g, PARAMS.complex.furniture_fraction_range)


# ------------------------------------------------------------------------------------------------
# Random rooms of each family
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def footprints() -> list[Polygon]:
    if DEFAULT_ILC_ROOT.is_dir():
        return load_ilc_footprints()
    return HAND_MADE_FOOTPRINTS


@pytest.fixture(scope="module")
def rooms(footprints: list[Polygon]) -> dict[str, list[FloorPlanGrid]]:
    out = {}
    for k, family in enumerate(("simple", "complex", "real")):
        rng = np.random.default_rng(100 + k)
        out[family] = [generate_room(rng, family, footprints=footprints) for _ in range(N_ROOMS)]  # type: ignore[arg-type]
    return out


@pytest.mark.parametrize("family", ["simple", "complex", "real"])
def test_random_rooms_are_valid(rooms: dict[str, list[FloorPlanGrid]], family: str) -> None:
    frac = PARAMS.family_params(family).furniture_fraction_range  # type: ignore[arg-type]
    for g in rooms[family]:
        assert g.n_cells == 64 and g.cell_size_m == 0.25
        check_room(g, frac)


def test_family_statistics(rooms: dict[str, list[FloorPlanGrid]]) -> None:
    stats = {f: [room_stats(g) for g in gs] for f, gs in rooms.items()}
    area = {f: np.array([s.area_m2 for s in st]) for f, st in stats.items()}
    diag = {f: np.array([s.diagonal_m for s in st]) for f, st in stats.items()}
    assert 11.0 <= area["complex"].mean() <= 17.0
    assert 5.0 <= diag["complex"].mean() <= 7.0
    assert 7.0 <= area["simple"].mean() <= 12.0
    assert 3.5 <= diag["simple"].mean() <= 5.0
    # Sizes vary widely, and complex rooms are bigger and busier than simple ones.
    assert area["complex"].min() < 6.0 and area["complex"].max() > 28.0
    assert area["complex"].min() >= 4.0 - 1e-9 and area["complex"].max() <= 40.0 + 1e-9
    furn = {f: np.mean([s.furniture_fraction for s in st]) for f, st in stats.items()}
    assert furn["complex"] > furn["simple"]
    doors = {f: np.bincount([s.n_doors for s in st], minlength=4) for f, st in stats.items()}
    assert doors["complex"][0] == 0 and all(doors["complex"][1:] > 0)


def test_rooms_are_placed_at_random_positions(rooms: dict[str, list[FloorPlanGrid]]) -> None:
    corners = {
        (int(np.flatnonzero(g.interior.any(1))[0]), int(np.flatnonzero(g.interior.any(0))[0]))
        for g in rooms["complex"]
    }
    assert len(corners) > N_ROOMS // 2


def test_simple_rooms_are_mostly_rectangles_and_l(rooms: dict[str, list[FloorPlanGrid]]) -> None:
    n_vert = [len(footprint_polygon(g).exterior.coords) - 1 for g in rooms["simple"]]
    assert np.mean([v <= 6 for v in n_vert]) > 0.9
    complex_vert = [len(footprint_polygon(g).exterior.coords) - 1 for g in rooms["complex"]]
    assert np.mean([v >= 8 for v in complex_vert]) > 0.3


# ------------------------------------------------------------------------------------------------
# Determinism, real footprints, furnish_footprint, errors, stats
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("family", ["simple", "complex", "real"])
def test_same_seed_same_room(family: str) -> None:
    a = generate_room(np.random.default_rng(5), family, footprints=HAND_MADE_FOOTPRINTS)  # type: ignore[arg-type]
    b = generate_room(np.random.default_rng(5), family, footprints=HAND_MADE_FOOTPRINTS)  # type: ignore[arg-type]
    assert np.array_equal(a.cells, b.cells)
    assert np.array_equal(a.seg_h, b.seg_h) and np.array_equal(a.seg_v, b.seg_v)
    c = generate_room(np.random.default_rng(6), family, footprints=HAND_MADE_FOOTPRINTS)  # type: ignore[arg-type]
    assert not np.array_equal(a.cells, c.cells)


def test_real_room_keeps_the_footprint() -> None:
    rng = np.random.default_rng(3)
    for _ in range(10):
        g = generate_room(rng, "real", footprints=[box(3.1, 7.3, 7.1, 10.3)])
        s = room_stats(g)
        assert s.area_m2 == pytest.approx(12.0)
        assert {round(s.width_m, 6), round(s.height_m, 6)} == {3.0, 4.0}
    fixed = RoomGenParams(real_random_rotation=False, real_random_mirror=False)
    for _ in range(5):
        s = room_stats(generate_room(rng, "real", params=fixed, footprints=[box(0, 0, 4, 3)]))
        assert (s.width_m, s.height_m) == (4.0, 3.0)


def test_real_needs_fitting_footprints() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(InvalidInputError, match="needs footprints"):
        generate_room(rng, "real")
    with pytest.raises(InvalidInputError, match="needs footprints"):
        generate_room(rng, "real", footprints=[])
    with pytest.raises(InvalidInputError, match="no footprint fits"):
        generate_room(rng, "real", footprints=[box(0, 0, 20, 3)])


def test_furnish_footprint_on_a_given_mask() -> None:
    interior = np.zeros((64, 64), bool)
    interior[10:30, 20:36] = True  # 5 m x 4 m
    interior[10:16, 20:26] = False  # an L
    g = furnish_footprint(interior, np.random.default_rng(0), family="complex")
    assert np.array_equal(g.interior, interior)
    check_room(g, PARAMS.complex.furniture_fraction_range)


def test_furnish_footprint_errors() -> None:
    rng = np.random.default_rng(0)
    tiny = np.zeros((16, 16), bool)
    tiny[4:8, 4:8] = True  # 1 m x 1 m: no wall takes a 0.75 m door 0.25 m from both corners
    with pytest.raises(InvalidInputError, match="door"):
        furnish_footprint(tiny, rng)
    with pytest.raises(EmptyGeometryError):
        furnish_footprint(np.zeros((16, 16), bool), rng)
    two = np.zeros((32, 32), bool)
    two[2:10, 2:10] = two[20:28, 20:28] = True
    with pytest.raises(InvalidInputError, match="components"):
        furnish_footprint(two, rng)
    with pytest.raises(InvalidInputError, match="square"):
        furnish_footprint(np.ones((8, 9), bool), rng)
    with pytest.raises(InvalidInputError, match="family"):
        furnish_footprint(np.pad(np.ones((8, 8), bool), 4), rng, family="villa")  # type: ignore[arg-type]


def test_params_validation() -> None:
    with pytest.raises(InvalidInputError):
        RoomGenParams(door_width_range_m=(1.25, 0.75))
    with pytest.raises(InvalidInputError):
        RoomGenParams(max_retries=0)


def test_other_grids() -> None:
    g = generate_room(np.random.default_rng(1), "simple", grid=GridParams(n_cells=48, cell_size_m=0.25))
    assert g.n_cells == 48
    check_room(g, PARAMS.simple.furniture_fraction_range)


def test_room_stats_known_answer() -> None:
    cells = np.zeros((20, 20), np.uint8)
    cells[2:14, 2:18] = Cell.IN  # 12 rows x 16 columns: 3 m x 4 m
    cells[2:4, 2:6] = Cell.FURN  # 8 cells
    door_h = np.zeros((21, 20), bool)
    door_h[2, 8:12] = True  # one 1 m door on the bottom wall
    s = room_stats(make_grid(cells, door_h=door_h))
    assert s.area_m2 == 12.0
    assert (s.width_m, s.height_m) == (4.0, 3.0)
    assert s.diagonal_m == pytest.approx(5.0)
    assert s.n_doors == 1
    assert s.furniture_fraction == pytest.approx(8 / 192)
    assert s.n_furniture_regions == 1
