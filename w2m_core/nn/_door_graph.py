"""The boundary-loop graph on which doors are classified (paper Sec. 4.2).

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 4.2.

Wang et al., "PlanIT: Planning and Instantiating Indoor Scenes with Relation Graph and Spatial Prior
Networks", SIGGRAPH 2019 (the room graph with opposite-wall edges).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.grid import HORIZONTAL, BoundaryLoop
from w2m_core.types import Seg

if TYPE_CHECKING:
    from torch_geometric.data import Data  # type: ignore[import-untyped]

K_CELLS = 10
"""Inverse-distance cells read to the right of every segment (the paper's k = 10)."""


def n_node_features(k_cells: int = K_CELLS) -> int:
    """Node feature width for ``k_cells`` inverse-distance cells: ``k_cells + 6``."""
    return 1 + 1 + k_cells + 4


N_NODE_FEATURES = n_node_features(K_CELLS)
"""Node features with the default ``k_cells = 10``: 16."""

N_END_FEATURES = 2
"""Node features :func:`build_door_graph` appends when given the walk's ends (cascade v2)."""

END_REACH_M = 2.0
"""Distances to the walk's nearest end are clipped at this and divided by it (features in [0, 1])."""

N_EDGE_FEATURES = 2
"""Edge features: orientation dissimilarity and normalised L1 midpoint distance."""

# Column layout of DoorGraph.x
COL_CORNER_M = 0
COL_ORIENTATION = 1
COL_IDM = 2


@dataclass(frozen=True, slots=True, eq=False)
class DoorGraph:
    """The boundary graph of one room: a node per boundary-loop segment.

    Node ``k`` is segment ``k`` of ``loop``. Arrays are read-only.

    Attributes
    ----------
    x : (m, F) float32 node features, ``F = k_cells + 6`` columns:

        - ``0``: distance along the loop from the segment's midpoint to the nearest corner, metres
          (0.125 m next to a corner with 0.25 m cells);
        - ``1``: orientation as one number, 0 horizontal, 1 vertical;
        - ``2 .. 2+k-1``: the inverse-distance map at the ``k`` cells to the right of the segment,
          nearest first: the inside cell, then stepping into the interior along the right-hand
          normal; once the ray crosses a boundary segment of the loop (it leaves the room) the
          remaining cells read 0;
        - ``k+2 .. k+5``: start x, start y, end x, end y of the segment in traversal order, grid frame,
          divided by the grid side ``n * cell_size_m`` (so in [0, 1]).
    edge_index : (2, E) int64, directed edges (source, target), both directions of every undirected
        edge, sorted by (source, target), no duplicates: ``prev``/``next`` along the loop and the
        opposite segment across the room (``BoundaryLoop.opposite``).
    edge_attr : (E, 2) float32 edge features:

        - ``0``: orientation dissimilarity ``1 - d_i . d_j`` with ``d`` the unit traversal directions
          (the paper's ``1 - s_i . s_j``): 0 for collinear neighbours, 1 at a corner, 2 for facing
          walls (a clockwise loop runs the two sides of a room in opposite directions);
        - ``1``: L1 distance between the segment midpoints divided by the grid side
          ``n * cell_size_m`` (0.25 m / 16 m = 0.015625 between neighbours on a 64 x 0.25 m grid).
    loop : the boundary loop the graph was built from.
    """

    x: NDArray[np.float32]
    edge_index: NDArray[np.int64]
    edge_attr: NDArray[np.float32]
    loop: BoundaryLoop

    def __post_init__(self) -> None:
        m = len(self.loop)
        if self.x.ndim != 2 or self.x.shape[0] != m:
            raise InvalidInputError(f"x has shape {self.x.shape}, expected ({m}, F): one row per segment")
        if self.edge_index.ndim != 2 or self.edge_index.shape[0] != 2:
            raise InvalidInputError(f"edge_index has shape {self.edge_index.shape}, expected (2, E)")
        e = self.edge_index.shape[1]
        if self.edge_attr.shape != (e, N_EDGE_FEATURES):
            raise InvalidInputError(
                f"edge_attr has shape {self.edge_attr.shape}, expected ({e}, {N_EDGE_FEATURES})"
            )
        if e and (self.edge_index.min() < 0 or self.edge_index.max() >= m):
            raise InvalidInputError(f"edge_index refers to nodes outside 0..{m - 1}")
        for name in ("x", "edge_index", "edge_attr"):
            getattr(self, name).flags.writeable = False

    @property
    def n_nodes(self) -> int:
        """Number of nodes (boundary segments)."""
        return int(self.x.shape[0])

    @property
    def n_edges(self) -> int:
        """Number of directed edges."""
        return int(self.edge_index.shape[1])


def _idm_to_the_right(loop: BoundaryLoop, idm: NDArray[np.float32], k_cells: int) -> NDArray[np.float32]:
    """(m, k) inverse distance at the k cells to the right of every segment, 0 past the room."""
    n = idm.shape[0]
    m = len(loop)
    if k_cells == 0:
        return np.zeros((m, 0), dtype=np.float32)
    on_loop_h = np.zeros((n + 1, n), dtype=bool)
    on_loop_v = np.zeros((n, n + 1), dtype=bool)
    horiz = loop.orientation == HORIZONTAL
    on_loop_h[loop.index[horiz, 0], loop.index[horiz, 1]] = True
    on_loop_v[loop.index[~horiz, 0], loop.index[~horiz, 1]] = True

    d = np.rint(loop.direction).astype(np.int64)  # (m, 2) as (dx, dy)
    step_j, step_i = d[:, 1], -d[:, 0]  # right-hand normal (dy, -dx) as (column, row) steps
    t = np.arange(k_cells)
    ci = loop.inside_cell[:, 0:1] + t[None, :] * step_i[:, None]  # (m, k)
    cj = loop.inside_cell[:, 1:2] + t[None, :] * step_j[:, None]
    in_grid = (ci >= 0) & (ci < n) & (cj >= 0) & (cj < n)
    # The segment crossed when leaving cell t towards t + 1.
    hz = horiz[:, None]
    exit_i = np.where(hz, ci + (step_i[:, None] > 0), ci)
    exit_j = np.where(hz, cj, cj + (step_j[:, None] > 0))
    ei_h, ej_h = np.clip(exit_i, 0, n), np.clip(exit_j, 0, n - 1)
    ei_v, ej_v = np.clip(exit_i, 0, n - 1), np.clip(exit_j, 0, n)
    leaves = np.where(hz, on_loop_h[ei_h, ej_h], on_loop_v[ei_v, ej_v]) | ~in_grid
    # Cell t counts if it is in the grid and no boundary was crossed before it.
    crossed_before = np.concatenate([np.zeros((m, 1), dtype=bool), np.cumsum(leaves, axis=1)[:, :-1] > 0], 1)
    valid = in_grid & ~crossed_before
    values = idm[np.clip(ci, 0, n - 1), np.clip(cj, 0, n - 1)]
    return np.where(valid, values, 0.0).astype(np.float32)


def _end_features(loop: BoundaryLoop, ends_m: NDArray[np.floating]) -> NDArray[np.float64]:
    """(m, 2) along-wall and across-wall distance from each segment's midpoint to the nearest walk end."""
    e = np.asarray(ends_m, dtype=np.float64).reshape(-1, 2)
    if e.shape[0] == 0 or not np.all(np.isfinite(e)):
        raise InvalidInputError(f"ends_m has shape {e.shape} or non-finite values; pass the (k, 2) walk ends")
    mid = 0.5 * (loop.start_m + loop.end_m)  # (m, 2)
    rel = e[None, :, :] - mid[:, None, :]  # (m, k, 2)
    nearest = np.argmin(np.hypot(rel[..., 0], rel[..., 1]), axis=1)
    r = rel[np.arange(len(mid)), nearest]  # (m, 2)
    along = np.abs(np.sum(r * loop.direction, axis=1))
    across = np.abs(r[:, 0] * loop.direction[:, 1] - r[:, 1] * loop.direction[:, 0])
    out: NDArray[np.float64] = np.minimum(np.stack([along, across], axis=1), END_REACH_M) / END_REACH_M
    return out


def build_door_graph(
    loop: BoundaryLoop,
    idm: NDArray[np.floating],
    k_cells: int = K_CELLS,
    ends_m: NDArray[np.floating] | None = None,
) -> DoorGraph:
    """The door-classification graph of a room's wall loop (paper Sec. 4.2).

    Parameters
    ----------
    loop : the room's clockwise boundary loop (``w2m_core.grid.extract_boundary_loop``).
    idm : (n, n) inverse-distance map of the walk (``w2m_core.grid.inverse_distance_map``), values
        in [0, 1], on the grid the loop was extracted from.
    k_cells : inverse-distance cells read to the right of every segment (paper: 10).
    ends_m : (k, 2) the walks' first and last points, grid frame, metres, or ``None``. Given, two
        columns are appended to ``x`` (cascade v2; people enter and leave through doors): the
        distance from the segment's midpoint to the nearest end along the wall and across it, each
        clipped at ``END_REACH_M`` and divided by it.

    Returns
    -------
    The graph; see :class:`DoorGraph` for the feature layout.

    Shape:
        - idm: :math:`(n, n)`.
        - Output ``x``: :math:`(m, k + 6)`, ``edge_index``: :math:`(2, E)`, ``edge_attr``:
          :math:`(E, 2)`, with ``m = len(loop)`` and ``2m <= E <= 4m``.

    Raises
    ------
    InvalidInputError
        If ``idm`` is not square, has non-finite values, or the loop does not fit its grid.

    Examples
    --------
    >>> from w2m_core.grid import extract_boundary_loop
    >>> interior = np.zeros((8, 8), dtype=bool); interior[2:4, 2:5] = True
    >>> g = build_door_graph(extract_boundary_loop(interior), np.zeros((8, 8)))
    >>> g.x.shape, g.edge_index.shape
    ((10, 16), (2, 30))
    """
    a = np.asarray(idm, dtype=np.float32)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InvalidInputError(f"idm has shape {a.shape}, expected a square (n, n)")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("idm has non-finite values; build it with inverse_distance_map")
    if k_cells < 0:
        raise InvalidInputError(f"k_cells is {k_cells}; it must be >= 0")
    n = a.shape[0]
    m = len(loop)
    if m == 0:
        raise InvalidInputError("the boundary loop is empty")
    if loop.inside_cell.min() < 0 or loop.inside_cell.max() >= n:
        raise InvalidInputError(f"the boundary loop does not fit a {n} x {n} grid; pass the idm of its grid")
    side_m = n * loop.cell_size_m

    corner_m = loop.distance_to_corner_m()
    corner_m = np.where(np.isfinite(corner_m), corner_m, 0.0)
    x = np.concatenate(
        [
            corner_m[:, None],
            loop.orientation[:, None].astype(np.float64),
            _idm_to_the_right(loop, a, k_cells),
            loop.start_m / side_m,
            loop.end_m / side_m,
            *([] if ends_m is None else [_end_features(loop, ends_m)]),
        ],
        axis=1,
    ).astype(np.float32)

    k = np.arange(m)
    nxt = (k + 1) % m
    opp = loop.opposite()
    src = np.concatenate([k, nxt, k, opp])
    dst = np.concatenate([nxt, k, opp, k])
    keep = src != dst
    pairs = np.unique(np.stack([src[keep], dst[keep]], axis=1), axis=0)  # sorted, deduplicated
    edge_index = np.ascontiguousarray(pairs.T.astype(np.int64))

    direction = loop.direction
    mid = 0.5 * (loop.start_m + loop.end_m)
    s, t = edge_index
    dissim = 1.0 - np.sum(direction[s] * direction[t], axis=1)
    l1 = np.abs(mid[s] - mid[t]).sum(axis=1) / side_m
    edge_attr = np.stack([dissim, l1], axis=1).astype(np.float32)
    return DoorGraph(x=x, edge_index=edge_index, edge_attr=edge_attr, loop=loop)


def n_walks_node_features(k_cells: int = K_CELLS) -> int:
    """Node feature width of :func:`build_walks_door_graph`: ``3 k_cells + 6``."""
    return n_node_features(k_cells) + 2 * k_cells


def build_walks_door_graph(
    loop: BoundaryLoop, walk_idms: NDArray[np.floating], k_cells: int = K_CELLS
) -> DoorGraph:
    """The door graph of a room with several registered walks: what every walk shows at each segment.

    Parameters
    ----------
    loop : the room's clockwise boundary loop.
    walk_idms : (w, n, n) inverse-distance maps of the room's registered walks, values in [0, 1].
    k_cells : inverse-distance cells read to the right of every segment.

    Returns
    -------
    The graph of :func:`build_door_graph` on the walks' fused map (their maximum), with ``2 k``
    more columns per node: ``k+6 .. 2k+5`` the mean over the walks of the ``k`` cells to the right
    (each walk's own reading), ``2k+6 .. 3k+5`` the share of the walks that came near each of those
    cells (reading > 0). Shape ``x``: :math:`(m, 3k + 6)`.

    Raises
    ------
    InvalidInputError
        As :func:`build_door_graph`, or if ``walk_idms`` is not (w, n, n) with w >= 1.
    """
    maps = np.asarray(walk_idms, dtype=np.float32)
    if maps.ndim != 3 or maps.shape[0] < 1:
        raise InvalidInputError(f"walk_idms has shape {maps.shape}, expected (w, n, n) with w >= 1")
    fused = build_door_graph(loop, maps.max(axis=0), k_cells)
    reads = np.stack([_idm_to_the_right(loop, m, k_cells) for m in maps])  # (w, m, k)
    x = np.concatenate([fused.x, reads.mean(axis=0), (reads > 0).mean(axis=0)], axis=1)
    return DoorGraph(
        x=x.astype(np.float32), edge_index=fused.edge_index, edge_attr=fused.edge_attr, loop=loop
    )


def door_labels(
    loop: BoundaryLoop, seg_h: NDArray[np.integer], seg_v: NDArray[np.integer]
) -> NDArray[np.int64]:
    """Node targets of a loop from segment labels: 1 where the segment is a door, else 0.

    Parameters
    ----------
    loop : the boundary loop.
    seg_h, seg_v : (n+1, n) and (n, n+1) segment labels (``Seg``), e.g. ``FloorPlanGrid.seg_h``.

    Returns
    -------
    (m,) int64, 1 = door, 0 = wall.
    """
    sh, sv = np.asarray(seg_h), np.asarray(seg_v)
    n = sh.shape[1] if sh.ndim == 2 else -1
    if sh.shape != (n + 1, n) or sv.shape != (n, n + 1):
        raise InvalidInputError(f"seg_h {sh.shape} and seg_v {sv.shape} are not (n+1, n) and (n, n+1)")
    horiz = loop.orientation == HORIZONTAL
    i, j = loop.index[:, 0], loop.index[:, 1]
    lab = np.where(
        horiz, sh[np.clip(i, 0, n), np.clip(j, 0, n - 1)], sv[np.clip(i, 0, n - 1), np.clip(j, 0, n)]
    )
    return np.asarray(lab == Seg.DOOR, dtype=np.int64)


def door_graph_to_pyg(graph: DoorGraph, y: NDArray[np.integer] | None = None) -> Data:
    """The graph as a PyTorch Geometric ``Data`` (tensors copied).

    Parameters
    ----------
    graph : the door graph.
    y : (m,) optional node targets, 1 = door, 0 = wall (see :func:`door_labels`).

    Returns
    -------
    ``Data(x (m, F) float32, edge_index (2, E) int64, edge_attr (E, 2) float32, y (m,) int64)``;
    ``y`` is absent when not given.
    """
    from torch_geometric.data import Data  # training only: planning does not import PyG

    data = Data(
        x=torch.from_numpy(np.array(graph.x, dtype=np.float32)),
        edge_index=torch.from_numpy(np.array(graph.edge_index, dtype=np.int64)),
        edge_attr=torch.from_numpy(np.array(graph.edge_attr, dtype=np.float32)),
        num_nodes=graph.n_nodes,
    )
    if y is not None:
        yy = np.asarray(y)
        if yy.shape != (graph.n_nodes,):
            raise InvalidInputError(f"y has shape {yy.shape}, expected ({graph.n_nodes},)")
        if yy.size and (yy.min() < 0 or yy.max() > 1):
            raise InvalidInputError("y must hold 0 (wall) or 1 (door)")
        data.y = torch.from_numpy(yy.astype(np.int64))
    return data


@dataclass(frozen=True, slots=True, eq=False)
class DoorGraphBatch:
    """Door graphs stacked into one disjoint graph, as the door network reads them.

    Attributes
    ----------
    x : (N, F) float32 node features of every graph, graph after graph.
    edge_index : (2, E) int64 edges, node numbers shifted by the nodes of the graphs before.
    edge_attr : (E, 2) float32 edge features.
    n_nodes : nodes per graph, in order (``N = sum(n_nodes)``).
    """

    x: torch.Tensor
    edge_index: torch.Tensor
    edge_attr: torch.Tensor
    n_nodes: tuple[int, ...]


def batch_door_graphs(graphs: Sequence[DoorGraph]) -> DoorGraphBatch:
    """Stack door graphs into one :class:`DoorGraphBatch` (as PyG's ``Batch.from_data_list``, without PyG).

    Raises
    ------
    InvalidInputError
        If no graph is given or their node features differ in width.
    """
    if not graphs:
        raise InvalidInputError("no door graph to batch")
    widths = {g.x.shape[1] for g in graphs}
    if len(widths) != 1:
        raise InvalidInputError(f"the door graphs have node features of widths {sorted(widths)}; use one")
    sizes = np.array([g.n_nodes for g in graphs], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    edge_index = np.concatenate([g.edge_index + o for g, o in zip(graphs, offsets, strict=True)], axis=1)
    return DoorGraphBatch(
        x=torch.from_numpy(np.concatenate([g.x for g in graphs])),
        edge_index=torch.from_numpy(np.ascontiguousarray(edge_index)),
        edge_attr=torch.from_numpy(np.concatenate([g.edge_attr for g in graphs])),
        n_nodes=tuple(int(k) for k in sizes),
    )
