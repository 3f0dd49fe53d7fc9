import numpy as np
import pytest
import torch
from numpy.typing import NDArray

from tests.common import furnished_room, l_room, u_room
from w2m_core import nn
from w2m_core.errors import InvalidInputError
from w2m_core.grid import HORIZONTAL, VERTICAL, BoundaryLoop, extract_boundary_loop, make_grid
from w2m_core.nn._door_graph import COL_CORNER_M, COL_IDM, COL_ORIENTATION

N = 64
SIDE_M = N * 0.25


def _l_loop() -> BoundaryLoop:
    cells = np.zeros((N, N), dtype=np.uint8)
    cells[20:32, 20:40] = 1
    cells[32:40, 20:28] = 1
    return extract_boundary_loop(make_grid(cells).interior)


def _coded_idm(n: int = N) -> NDArray[np.float32]:
    """A hand-placed idm whose value names its cell: (i * n + j + 1) / (n * n)."""
    i, j = np.mgrid[0:n, 0:n]
    return np.asarray((i * n + j + 1) / (n * n), dtype=np.float32)


def _node(loop: BoundaryLoop, orientation: int, i: int, j: int) -> int:
    hit = np.nonzero((loop.orientation == orientation) & (loop.index[:, 0] == i) & (loop.index[:, 1] == j))[0]
    assert hit.size == 1
    return int(hit[0])


def _edge_set(g: nn.DoorGraph) -> set[tuple[int, int]]:
    return {(int(a), int(b)) for a, b in g.edge_index.T}


def test_node_count_is_perimeter_and_shapes() -> None:
    loop = _l_loop()
    g = nn.build_door_graph(loop, np.zeros((N, N), dtype=np.float32))
    # A rectilinear L has the perimeter of its 20 x 20 bounding box.
    assert g.n_nodes == len(loop) == 80
    assert g.x.shape == (80, nn.N_NODE_FEATURES) == (80, 16)
    assert g.x.dtype == np.float32 and g.edge_attr.dtype == np.float32 and g.edge_index.dtype == np.int64
    assert g.edge_attr.shape == (g.n_edges, nn.N_EDGE_FEATURES)
    assert np.all(np.isfinite(g.x)) and np.all(np.isfinite(g.edge_attr))
    assert nn.n_node_features(3) == 9


def test_every_node_has_prev_and_next_edges_and_edges_are_symmetric_and_unique() -> None:
    g = nn.build_door_graph(_l_loop(), _coded_idm())
    edges = _edge_set(g)
    m = g.n_nodes
    for k in range(m):
        assert (k, (k + 1) % m) in edges and ((k + 1) % m, k) in edges
    assert all((b, a) in edges for a, b in edges)
    assert len(edges) == g.n_edges  # no duplicates
    assert all(a != b for a, b in edges)
    # Sorted by (source, target).
    keys = g.edge_index[0] * m + g.edge_index[1]
    assert np.all(np.diff(keys) > 0)


def test_opposite_edges_connect_facing_parallel_segments() -> None:
    loop = _l_loop()
    g = nn.build_door_graph(loop, np.zeros((N, N)))
    edges = _edge_set(g)
    opp = loop.opposite()
    d = loop.direction
    for k in range(len(loop)):
        assert (k, int(opp[k])) in edges and (int(opp[k]), k) in edges
        assert loop.orientation[k] == loop.orientation[opp[k]]
        assert np.dot(d[k], d[opp[k]]) == pytest.approx(-1.0)
    # Known answers: the bottom wall under the arm faces the arm's top wall, the rest faces the block top.
    assert opp[_node(loop, HORIZONTAL, 20, 24)] == _node(loop, HORIZONTAL, 40, 24)
    assert opp[_node(loop, HORIZONTAL, 20, 30)] == _node(loop, HORIZONTAL, 32, 30)
    assert opp[_node(loop, VERTICAL, 25, 20)] == _node(loop, VERTICAL, 25, 40)
    # Edge features of that last pair: dissimilarity 1 - (-1) = 2, L1 = 5 m over the 16 m grid side.
    a, b = _node(loop, VERTICAL, 25, 20), _node(loop, VERTICAL, 25, 40)
    e = np.nonzero((g.edge_index[0] == a) & (g.edge_index[1] == b))[0][0]
    assert g.edge_attr[e].tolist() == pytest.approx([2.0, 5.0 / SIDE_M])


def test_neighbour_edge_features() -> None:
    loop = _l_loop()
    g = nn.build_door_graph(loop, np.zeros((N, N)))
    m = len(loop)
    src, dst = g.edge_index
    neighbour = (dst == (src + 1) % m) | (src == (dst + 1) % m)
    corner = loop.is_corner_after[np.where(dst == (src + 1) % m, src, dst)]
    assert np.allclose(g.edge_attr[neighbour, 1], 0.25 / SIDE_M)
    assert np.allclose(g.edge_attr[neighbour & corner, 0], 1.0)
    assert np.allclose(g.edge_attr[neighbour & ~corner, 0], 0.0)


def test_corner_distance_feature() -> None:
    loop = _l_loop()
    g = nn.build_door_graph(loop, np.zeros((N, N)))
    next_to_corner = loop.is_corner_after | np.roll(loop.is_corner_after, 1)
    assert np.allclose(g.x[next_to_corner, COL_CORNER_M], 0.125)
    assert np.all(g.x[~next_to_corner, COL_CORNER_M] >= 0.375 - 1e-6)
    # The middle of the 20-cell bottom wall is 10 cells from either corner: 2.375 m for segment 10 of 20.
    assert g.x[_node(loop, HORIZONTAL, 20, 30), COL_CORNER_M] == pytest.approx(2.375)


def test_orientation_and_coordinate_features() -> None:
    loop = _l_loop()
    g = nn.build_door_graph(loop, np.zeros((N, N)))
    assert np.array_equal(g.x[:, COL_ORIENTATION], loop.orientation.astype(np.float32))
    k = _node(loop, HORIZONTAL, 20, 30)  # bottom wall, traversed west: from x = 31 c to x = 30 c
    assert g.x[k, -4:].tolist() == pytest.approx(
        [31 * 0.25 / SIDE_M, 20 * 0.25 / SIDE_M, 30 * 0.25 / SIDE_M, 20 * 0.25 / SIDE_M]
    )
    assert g.x[:, -4:].min() >= 0.0 and g.x[:, -4:].max() <= 1.0


def test_idm_features_read_the_cells_to_the_right() -> None:
    loop = _l_loop()
    idm = _coded_idm()
    g = nn.build_door_graph(loop, idm)
    cols = slice(COL_IDM, COL_IDM + 10)
    # Bottom wall at column 30: into the interior upwards, rows 20..29.
    assert np.array_equal(g.x[_node(loop, HORIZONTAL, 20, 30), cols], idm[20:30, 30])
    # Top of the block at column 30 (interior below): rows 31 down to 22.
    assert np.array_equal(g.x[_node(loop, HORIZONTAL, 32, 30), cols], idm[31:21:-1, 30])
    # Right wall of the 8-cell-wide arm: columns 27 down to 20, then the ray has left the room.
    expected = np.r_[idm[35, 27:19:-1], 0.0, 0.0].astype(np.float32)
    assert np.array_equal(g.x[_node(loop, VERTICAL, 35, 28), cols], expected)
    # Left wall at row 25: columns 20..29.
    assert np.array_equal(g.x[_node(loop, VERTICAL, 25, 20), cols], idm[25, 20:30])


def test_walks_graph_reads_the_fused_map_the_mean_and_the_share_of_walks() -> None:
    """Two walks: one shows the coded map, the other only the cells of row 20 (the bottom row)."""
    loop = _l_loop()
    a = _coded_idm()
    b = np.zeros_like(a)
    b[20, :] = 0.5
    g = nn.build_walks_door_graph(loop, np.stack([a, b]))
    assert g.x.shape == (len(loop), nn.n_walks_node_features()) == (80, 36)
    fused = nn.build_door_graph(loop, np.maximum(a, b))
    assert np.array_equal(g.x[:, : nn.N_NODE_FEATURES], fused.x)
    assert np.array_equal(g.edge_index, fused.edge_index) and np.array_equal(g.edge_attr, fused.edge_attr)
    k = _node(loop, HORIZONTAL, 20, 30)  # bottom wall at column 30: rows 20..29 upwards
    mean = g.x[k, nn.N_NODE_FEATURES : nn.N_NODE_FEATURES + 10]
    share = g.x[k, nn.N_NODE_FEATURES + 10 :]
    assert np.allclose(mean, (a[20:30, 30] + np.r_[0.5, np.zeros(9)]) / 2)
    assert np.array_equal(share, np.r_[1.0, np.full(9, 0.5)].astype(np.float32))
    # one walk: its own graph, its mean, and a share of 1 wherever it came near
    one = nn.build_walks_door_graph(loop, b[None])
    assert np.array_equal(
        one.x[:, COL_IDM : COL_IDM + 10], one.x[:, nn.N_NODE_FEATURES : nn.N_NODE_FEATURES + 10]
    )
    with pytest.raises(InvalidInputError, match="walk_idms"):
        nn.build_walks_door_graph(loop, a)


def test_idm_ray_stops_at_the_first_wall() -> None:
    # A "C": the ray up from the bottom wall leaves the room at row 3 and would re-enter at row 6.
    n = 16
    cells = np.zeros((n, n), dtype=np.uint8)
    cells[0:3, 0:10] = 1
    cells[3:6, 0:3] = 1
    cells[6:9, 0:10] = 1
    loop = extract_boundary_loop(make_grid(cells).interior)
    idm = np.ones((n, n), dtype=np.float32)
    g = nn.build_door_graph(loop, idm)
    row = g.x[_node(loop, HORIZONTAL, 0, 5), COL_IDM : COL_IDM + 10]
    assert row.tolist() == [1.0, 1.0, 1.0] + [0.0] * 7
    # At the grid border the ray leaves the grid: the top wall of the lower bar at row 3 reads down.
    row = g.x[_node(loop, HORIZONTAL, 3, 5), COL_IDM : COL_IDM + 10]
    assert row.tolist() == [1.0, 1.0, 1.0] + [0.0] * 7


def test_room_with_a_one_cell_wide_corridor() -> None:
    cells = np.zeros((N, N), dtype=np.uint8)
    cells[20:30, 20:30] = 1
    cells[25, 30:40] = 1  # a 1-cell-wide, 10-cell-long corridor
    loop = extract_boundary_loop(make_grid(cells).interior)
    idm = _coded_idm()
    g = nn.build_door_graph(loop, idm)
    assert g.n_nodes == 40 + 20
    assert np.all(np.isfinite(g.x)) and np.all(np.isfinite(g.edge_attr))
    edges = _edge_set(g)
    top, bottom = _node(loop, HORIZONTAL, 26, 35), _node(loop, HORIZONTAL, 25, 35)
    assert (top, bottom) in edges and (bottom, top) in edges
    cols = slice(COL_IDM, COL_IDM + 10)
    assert g.x[top, cols].tolist() == pytest.approx([float(idm[25, 35])] + [0.0] * 9)
    # The dead end: both sides of the corridor's last cell are next to a corner.
    end = _node(loop, VERTICAL, 25, 40)
    assert g.x[end, COL_CORNER_M] == pytest.approx(0.125)
    assert g.x[top, COL_CORNER_M] == pytest.approx(0.125 + 4 * 0.25)


def test_single_cell_room() -> None:
    cells = np.zeros((4, 4), dtype=np.uint8)
    cells[1, 1] = 1
    g = nn.build_door_graph(extract_boundary_loop(make_grid(cells).interior), np.zeros((4, 4)))
    assert g.n_nodes == 4
    assert g.n_edges == 12  # every pair of the 4 segments but none twice: 4 prev/next pairs + 2 opposite
    assert np.allclose(g.x[:, COL_CORNER_M], 0.125)


@pytest.mark.parametrize("room", [l_room, u_room, furnished_room], ids=["L", "U", "furnished"])
def test_canonical_rooms_build(room: object) -> None:
    grid = room()  # type: ignore[operator]
    g = nn.build_door_graph(extract_boundary_loop(grid.interior), _coded_idm())
    assert np.all(np.isfinite(g.x))
    assert 2 * g.n_nodes <= g.n_edges <= 4 * g.n_nodes


def test_door_labels_and_pyg_conversion() -> None:
    grid = furnished_room()
    loop = extract_boundary_loop(grid.interior)
    y = nn.door_labels(loop, grid.seg_h, grid.seg_v)
    assert y.shape == (len(loop),) and y.sum() == 4
    assert set(np.nonzero(y)[0]) == {_node(loop, HORIZONTAL, 24, j) for j in range(26, 30)}
    g = nn.build_door_graph(loop, _coded_idm())
    data = nn.door_graph_to_pyg(g, y)
    assert data.num_nodes == g.n_nodes
    assert data.x.dtype == torch.float32 and data.edge_index.dtype == torch.int64
    assert torch.equal(data.y, torch.from_numpy(y))
    assert torch.equal(data.edge_index, torch.from_numpy(np.array(g.edge_index)))
    assert "y" not in nn.door_graph_to_pyg(g)
    with pytest.raises(InvalidInputError, match="y has shape"):
        nn.door_graph_to_pyg(g, y[:-1])


def test_graph_arrays_are_read_only() -> None:
    g = nn.build_door_graph(_l_loop(), np.zeros((N, N)))
    with pytest.raises(ValueError, match="read-only"):
        g.x[0, 0] = 1.0


def test_bad_inputs_raise() -> None:
    loop = _l_loop()
    with pytest.raises(InvalidInputError, match="square"):
        nn.build_door_graph(loop, np.zeros((N, N + 1)))
    with pytest.raises(InvalidInputError, match="does not fit"):
        nn.build_door_graph(loop, np.zeros((16, 16)))
    bad = np.zeros((N, N))
    bad[0, 0] = np.nan
    with pytest.raises(InvalidInputError, match="non-finite"):
        nn.build_door_graph(loop, bad)


def test_walk_end_features_measure_along_and_across_the_wall() -> None:
    """The L's top wall runs along y = 5.0 m (row 20) from x = 5.0 to 10.0 m. A walk end on that wall
    line at x = 7.0 m: the segment with midpoint (7.125, 5.0) reads 0.125 m along the wall, 0 across,
    i.e. (0.0625, 0) after dividing by END_REACH_M = 2 m; an end 0.5 m inside at the same x reads
    0.5 m across. Far segments saturate at 1."""
    loop = _l_loop()
    base = nn.build_door_graph(loop, _coded_idm())
    ends = np.array([[7.0, 5.0], [7.0, 5.5]])
    g = nn.build_door_graph(loop, _coded_idm(), ends_m=ends)
    assert g.x.shape == (len(loop), nn.N_NODE_FEATURES + nn.N_END_FEATURES)
    assert np.array_equal(g.x[:, : nn.N_NODE_FEATURES], base.x)
    k = _node(loop, HORIZONTAL, 20, 28)  # the segment from x = 7.0 to 7.25 m on row 20
    assert g.x[k, -2:] == pytest.approx([0.125 / 2.0, 0.0])
    g_in = nn.build_door_graph(loop, _coded_idm(), ends_m=ends[1:])
    assert g_in.x[k, -2:] == pytest.approx([0.125 / 2.0, 0.5 / 2.0])
    far = _node(loop, VERTICAL, 35, 20)  # the left wall at x = 5.0 m, y = 8.75 .. 9.0 m
    assert g.x[far, -2:] == pytest.approx([1.0, 1.0])
    with pytest.raises(InvalidInputError, match="ends_m"):
        nn.build_door_graph(loop, _coded_idm(), ends_m=np.array([[np.nan, 1.0]]))
