"""EdgeConditionedConv against PyTorch Geometric's NNConv, which it replaces at planning time."""

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch  # type: ignore[import-untyped]
from torch_geometric.nn import NNConv  # type: ignore[import-untyped]

from tests.common import furnished_room, l_room, u_room
from w2m_core.errors import InvalidInputError
from w2m_core.grid import extract_boundary_loop
from w2m_core.nn import (
    DoorGCN,
    EdgeConditionedConv,
    batch_door_graphs,
    build_door_graph,
    door_graph_to_pyg,
)
from w2m_core.nn._door_gcn import _filter_network


def _room_graphs() -> list:  # type: ignore[type-arg]
    rng = np.random.default_rng(3)
    graphs = []
    for room in (furnished_room, l_room, u_room):
        loop = extract_boundary_loop(room().interior)
        graphs.append(build_door_graph(loop, rng.random((64, 64)).astype(np.float32)))
    return graphs


@pytest.mark.parametrize("channels", [(18, 64), (128, 128), (64, 2)])
def test_initialisation_draws_what_nnconv_draws(channels: tuple[int, int]) -> None:
    c_in, c_out = channels
    torch.manual_seed(11)
    ref = NNConv(c_in, c_out, _filter_network(2, c_in, c_out), aggr="mean")
    torch.manual_seed(11)
    ours = EdgeConditionedConv(c_in, c_out, _filter_network(2, c_in, c_out))
    a, b = ref.state_dict(), ours.state_dict()
    assert sorted(a) == sorted(b)
    for key in a:
        assert torch.equal(a[key], b[key]), key


def test_forward_and_gradients_match_nnconv_on_room_graphs() -> None:
    graphs = _room_graphs()
    batch = Batch.from_data_list([door_graph_to_pyg(g) for g in graphs])
    torch.manual_seed(0)
    ref = NNConv(16, 32, _filter_network(2, 16, 32), aggr="mean")
    ours = EdgeConditionedConv(16, 32, _filter_network(2, 16, 32))
    ours.load_state_dict(ref.state_dict())
    x = batch.x.clone().requires_grad_(True)
    x2 = batch.x.clone().requires_grad_(True)
    y_ref = ref(x, batch.edge_index, batch.edge_attr)
    y_ours = ours(x2, batch.edge_index, batch.edge_attr)
    torch.testing.assert_close(y_ours, y_ref, atol=1e-5, rtol=1e-5)
    y_ref.square().sum().backward()
    y_ours.square().sum().backward()
    torch.testing.assert_close(x2.grad, x.grad, atol=1e-4, rtol=1e-4)
    for (name, p_ref), (_, p_ours) in zip(ref.named_parameters(), ours.named_parameters(), strict=True):
        torch.testing.assert_close(p_ours.grad, p_ref.grad, atol=1e-4, rtol=1e-4, msg=name)


def test_a_node_without_incoming_edges_gets_its_root_term_alone() -> None:
    torch.manual_seed(0)
    conv = EdgeConditionedConv(3, 2, _filter_network(1, 3, 2))
    x = torch.randn(3, 3)
    edge_index = torch.tensor([[0], [1]])  # 0 -> 1 only
    out = conv(x, edge_index, torch.ones(1, 1))
    torch.testing.assert_close(out[2], conv.lin(x[2]) + conv.bias)
    torch.testing.assert_close(out[0], conv.lin(x[0]) + conv.bias)


def test_batched_graphs_give_pyg_batches_logits() -> None:
    graphs = _room_graphs()
    torch.manual_seed(0)
    net = DoorGCN().eval()
    with torch.inference_mode():
        ours = net(batch_door_graphs(graphs))
        ref = net(Batch.from_data_list([door_graph_to_pyg(g) for g in graphs]))
    assert batch_door_graphs(graphs).n_nodes == tuple(g.n_nodes for g in graphs)
    torch.testing.assert_close(ours, ref)


def test_batching_nothing_or_mixed_widths_is_refused() -> None:
    graphs = _room_graphs()
    loop = graphs[0].loop
    wide = build_door_graph(loop, np.zeros((64, 64), np.float32), ends_m=np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="no door graph"):
        batch_door_graphs([])
    with pytest.raises(InvalidInputError, match="widths"):
        batch_door_graphs([graphs[0], wide])
