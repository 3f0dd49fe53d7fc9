import numpy as np
import pytest
import torch
from torch.nn import functional
from torch_geometric.data import Batch, Data  # type: ignore[import-untyped]

from tests.common import furnished_room, l_room, rect_cells, u_room
from w2m_core.errors import InvalidInputError
from w2m_core.grid import extract_boundary_loop, make_grid
from w2m_core.nn import (
    BLOCK_WIDTHS,
    N_NODE_FEATURES,
    DoorGCN,
    balanced_door_weight,
    build_door_graph,
    door_graph_to_pyg,
    door_labels,
    door_loss,
    gcn_train_step,
    make_optimiser,
)


def _graphs() -> list[Data]:
    rng = np.random.default_rng(0)
    out = []
    for room in (furnished_room, l_room, u_room):
        grid = room()
        loop = extract_boundary_loop(grid.interior)
        idm = rng.random((64, 64)).astype(np.float32)
        out.append(door_graph_to_pyg(build_door_graph(loop, idm), door_labels(loop, grid.seg_h, grid.seg_v)))
    return out


def test_output_shape_on_a_batch_of_three_graphs() -> None:
    torch.manual_seed(0)
    graphs = _graphs()
    batch = Batch.from_data_list(graphs)
    net = DoorGCN().eval()
    with torch.no_grad():
        out = net(batch)
        assert out.shape == (batch.num_nodes, 2)
        assert torch.isfinite(out).all()
        # Batching is block-diagonal: each graph's rows equal that graph run alone (eval mode).
        parts = torch.split(out, [g.num_nodes for g in graphs])
        for g, part in zip(graphs, parts, strict=True):
            assert torch.allclose(net(g), part, atol=1e-5)


def test_permutation_equivariance() -> None:
    torch.manual_seed(1)
    g = _graphs()[1]
    net = DoorGCN().eval()
    n, e = g.num_nodes, g.edge_index.shape[1]
    perm = torch.randperm(n)  # new node k is old node perm[k]
    inv = torch.empty_like(perm)
    inv[perm] = torch.arange(n)
    eperm = torch.randperm(e)
    g2 = Data(x=g.x[perm], edge_index=inv[g.edge_index[:, eperm]], edge_attr=g.edge_attr[eperm], num_nodes=n)
    with torch.no_grad():
        assert torch.allclose(net(g2), net(g)[perm], atol=1e-5)


def test_last_block_gives_raw_logits() -> None:
    torch.manual_seed(2)
    net = DoorGCN()
    with torch.no_grad():
        out = net(Batch.from_data_list(_graphs()))
    assert (out < 0).any()  # no ReLU on the logits
    assert len(net.convs) == 5 and len(net.norms) == 4
    assert [c.out_channels for c in net.convs] == list(BLOCK_WIDTHS) == [64, 128, 128, 64, 2]


def test_filter_networks_are_three_layers_16_32() -> None:
    net = DoorGCN()
    widths = []
    for conv in net.convs:
        fnet = conv.nn
        assert isinstance(fnet, torch.nn.Sequential)
        widths.append([m.out_features for m in fnet if isinstance(m, torch.nn.Linear)])
    assert widths[0] == [16, 32, N_NODE_FEATURES * 64]
    assert widths[2] == [16, 32, 128 * 128]


def test_parameter_count_matches_docstring() -> None:
    assert DoorGCN().n_parameters() == 1_157_394


def _tiny_batch() -> Batch:
    """The furnished room (4 door segments) and a 1.5 x 2 m room with a 3-segment door: 84 nodes."""
    c = rect_cells(30, 38, 30, 36)
    door_v = np.zeros((64, 65), dtype=bool)
    door_v[32:35, 36] = True
    graphs = []
    for seed, grid in enumerate((furnished_room(), make_grid(c, door_v=door_v))):
        loop = extract_boundary_loop(grid.interior)
        idm = np.random.default_rng(seed).random((64, 64)).astype(np.float32)
        graphs.append(
            door_graph_to_pyg(build_door_graph(loop, idm), door_labels(loop, grid.seg_h, grid.seg_v))
        )
    return Batch.from_data_list(graphs)


def test_training_overfits_a_tiny_batch() -> None:
    torch.manual_seed(0)
    batch = _tiny_batch()
    assert int(batch.y.sum()) == 7
    net = DoorGCN()
    opt = make_optimiser(net, lr=1e-3)
    losses = [gcn_train_step(net, opt, batch) for _ in range(20)]
    assert losses[-1] < 0.2 * losses[0]
    with torch.no_grad():  # still in training mode: batch statistics, as in the steps
        pred = net(batch).argmax(1)
    door = batch.y == 1
    assert (pred[door] == 1).float().mean() > 0.8
    assert (pred[~door] == 0).float().mean() > 0.9


def test_door_loss_is_class_weighted_cross_entropy() -> None:
    torch.manual_seed(3)
    z = torch.randn(6, 2)
    y = torch.tensor([0, 0, 0, 0, 1, 1])
    expected = functional.cross_entropy(z, y, weight=torch.tensor([1.0, 2.0]))
    assert torch.allclose(door_loss(z, y, door_weight=2.0), expected)
    assert balanced_door_weight(y) == 2.0
    assert balanced_door_weight(torch.zeros(3, dtype=torch.long)) == 1.0
    with pytest.raises(InvalidInputError, match="door_weight"):
        door_loss(z, y, door_weight=0.0)
    with pytest.raises(InvalidInputError, match="logits"):
        door_loss(torch.zeros(6, 3), y, door_weight=1.0)


def test_bad_graph_raises() -> None:
    net = DoorGCN()
    g = _graphs()[0]
    with pytest.raises(InvalidInputError, match="x has shape"):
        net(Data(x=g.x[:, :5], edge_index=g.edge_index, edge_attr=g.edge_attr))
    with pytest.raises(InvalidInputError, match="edge_attr"):
        net(Data(x=g.x, edge_index=g.edge_index))
    with pytest.raises(InvalidInputError, match="targets"):
        gcn_train_step(
            net, make_optimiser(net, 1e-3), Data(x=g.x, edge_index=g.edge_index, edge_attr=g.edge_attr)
        )
