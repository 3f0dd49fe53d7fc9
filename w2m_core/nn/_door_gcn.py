"""The edge-conditioned graph network that labels boundary segments as door or wall (paper Sec. 4.2, 6).

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 4.2 and 6.

Simonovsky and Komodakis, "Dynamic Edge-Conditioned Filters in Convolutional Neural Networks on
Graphs", CVPR 2017.
"""

from __future__ import annotations

from typing import Protocol

import torch
from torch import Tensor, nn
from torch.nn import functional

from w2m_core.errors import InvalidInputError
from w2m_core.nn._door_graph import N_EDGE_FEATURES, N_NODE_FEATURES
from w2m_core.nn._edge_conv import EdgeConditionedConv, edge_groups


class GraphTensors(Protocol):
    """What the door network reads from a graph or a batch of graphs.

    A PyG ``Data`` / ``Batch`` (training), or a :class:`~w2m_core.nn.DoorGraphBatch` (planning).
    """

    @property
    def x(self) -> Tensor: ...
    @property
    def edge_index(self) -> Tensor: ...
    @property
    def edge_attr(self) -> Tensor: ...


BLOCK_WIDTHS = (64, 128, 128, 64, 2)
"""Output depth of the five edge-conditioned convolution blocks (paper Sec. 6)."""

FILTER_HIDDEN = (16, 32)
"""Hidden widths of every filter-generating network (paper Sec. 6)."""


def _filter_network(n_edge_features: int, in_channels: int, out_channels: int) -> nn.Sequential:
    """Edge features (E, n_edge) -> flattened filters (E, in * out): FC 16, ReLU, FC 32, ReLU, FC."""
    h1, h2 = FILTER_HIDDEN
    return nn.Sequential(
        nn.Linear(n_edge_features, h1),
        nn.ReLU(),
        nn.Linear(h1, h2),
        nn.ReLU(),
        nn.Linear(h2, in_channels * out_channels),
    )


class DoorGCN(nn.Module):
    r"""Dynamic edge-conditioned GCN (ECC) classifying every boundary segment as wall (0) or door (1).

    Five edge-conditioned convolutions (:class:`~w2m_core.nn.EdgeConditionedConv`, PyG's ``NNConv``
    with mean aggregation, computed once per distinct edge feature) with output depths 64, 128, 128,
    64, 2. Each convolution computes

    .. math:: x'_i = \Theta x_i + b + \frac{1}{|N(i)|} \sum_{j \in N(i)} h_\Theta(e_{j,i})\, x_j

    where :math:`h_\Theta` is a filter-generating network of three fully-connected layers
    (16, 32, ``in * out``) with ReLUs between them, applied to the edge features :math:`e_{j,i}`.
    Neighbour messages are averaged (``aggr="mean"``, as in Simonovsky and Komodakis), so nodes with
    and without an opposite-wall edge see messages on the same scale.

    Blocks 1 to 4 are followed by batch norm and ReLU. The fifth block outputs the class logits and
    has neither: the paper lists BN + ReLU for every block, but logits after a ReLU cannot be
    negative (a zero lower bound on both logits squashes the softmax), and a BN on two logits would
    only re-centre them, so they are left raw for the cross entropy.

    Parameters
    ----------
    n_node_features : node feature width (16 for ``k_cells = 10``, see ``build_door_graph``).
    n_edge_features : edge feature width (2).
    widths : output depths of the blocks; the last is the number of classes.

    Shape:
        - Input: a PyG ``Data``/``Batch`` with ``x`` :math:`(N, F_{node})`, ``edge_index``
          :math:`(2, E)`, ``edge_attr`` :math:`(E, F_{edge})`.
        - Output: :math:`(N, 2)` logits, column 1 = door.

    Notes
    -----
    Measured parameter count with the defaults: 1 157 394 (``DoorGCN().n_parameters()``). Nearly
    all of it is in the last layers of the filter networks (33 weights per filter entry); each
    distinct edge feature row gets one (in, out) filter, 64 KiB in the 128 x 128 block.

    Examples
    --------
    >>> from w2m_core.nn import DoorGraphBatch
    >>> net = DoorGCN().eval()
    >>> g = DoorGraphBatch(x=torch.zeros(4, 16), edge_index=torch.tensor([[0, 1, 2, 3], [1, 2, 3, 0]]),
    ...                    edge_attr=torch.zeros(4, 2), n_nodes=(4,))
    >>> net(g).shape
    torch.Size([4, 2])
    """

    def __init__(
        self,
        n_node_features: int = N_NODE_FEATURES,
        n_edge_features: int = N_EDGE_FEATURES,
        widths: tuple[int, ...] = BLOCK_WIDTHS,
    ) -> None:
        super().__init__()
        if not widths or min(widths) < 1 or n_node_features < 1 or n_edge_features < 1:
            raise InvalidInputError(
                f"DoorGCN needs positive widths; got nodes={n_node_features}, edges={n_edge_features}, "
                f"blocks={widths}"
            )
        self.n_node_features = n_node_features
        self.n_edge_features = n_edge_features
        self.convs = nn.ModuleList()
        self.norms = nn.ModuleList()
        c_in = n_node_features
        for c_out in widths:
            filters = _filter_network(n_edge_features, c_in, c_out)
            self.convs.append(EdgeConditionedConv(c_in, c_out, filters))
            c_in = c_out
        for c_out in widths[:-1]:
            self.norms.append(nn.BatchNorm1d(c_out))

    def n_parameters(self) -> int:
        """Number of trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)

    def forward(self, data: GraphTensors) -> Tensor:
        """Door/wall logits of every node of a graph or a batch of graphs.

        Parameters
        ----------
        data : a ``DoorGraphBatch`` or PyG ``Data`` / ``Batch`` with ``x``, ``edge_index`` and
            ``edge_attr``.

        Returns
        -------
        (N, 2) logits; ``softmax(...)[:, 1]`` is the door probability.

        Raises
        ------
        InvalidInputError
            If a field is missing or has the wrong width.
        """
        x, edge_index, edge_attr = _graph_tensors(data, self.n_node_features, self.n_edge_features)
        h = x
        last = len(self.convs) - 1
        groups = edge_groups(edge_attr) if edge_index.shape[1] else None
        for b, conv in enumerate(self.convs):
            h = conv(h, edge_index, edge_attr, groups)
            if b < last:
                h = functional.relu(self.norms[b](h))
        return h


def _graph_tensors(data: GraphTensors, n_node: int, n_edge: int) -> tuple[Tensor, Tensor, Tensor]:
    x = getattr(data, "x", None)
    edge_index = getattr(data, "edge_index", None)
    edge_attr = getattr(data, "edge_attr", None)
    if not isinstance(x, Tensor) or not isinstance(edge_index, Tensor) or not isinstance(edge_attr, Tensor):
        raise InvalidInputError("the graph needs x, edge_index and edge_attr tensors (see door_graph_to_pyg)")
    if x.ndim != 2 or x.shape[1] != n_node:
        raise InvalidInputError(f"x has shape {tuple(x.shape)}, the network expects (N, {n_node})")
    if edge_index.ndim != 2 or edge_index.shape[0] != 2:
        raise InvalidInputError(f"edge_index has shape {tuple(edge_index.shape)}, expected (2, E)")
    if tuple(edge_attr.shape) != (edge_index.shape[1], n_edge):
        raise InvalidInputError(
            f"edge_attr has shape {tuple(edge_attr.shape)}, expected ({edge_index.shape[1]}, {n_edge})"
        )
    return x, edge_index, edge_attr


def door_loss(logits: Tensor, y: Tensor, door_weight: float) -> Tensor:
    r"""Class-weighted cross entropy against the door/wall imbalance.

    Walls get weight 1 and doors ``door_weight``; the loss is the weighted mean
    :math:`\sum_i w_{y_i} \ell_i / \sum_i w_{y_i}` (``torch.nn.functional.cross_entropy`` with ``weight``). A
    balanced choice is ``door_weight = n_wall / n_door`` over the training set (doors are ~5 to 10 %
    of the boundary segments in typical rooms).

    Parameters
    ----------
    logits : (N, 2) logits, column 1 = door.
    y : (N,) integer targets, 1 = door, 0 = wall.
    door_weight : weight of a door node relative to a wall node (> 0).

    Returns
    -------
    Scalar tensor.

    Shape:
        - logits: :math:`(N, 2)`; y: :math:`(N,)`. Output: :math:`()`.

    Examples
    --------
    >>> z = torch.zeros(3, 2)
    >>> round(float(door_loss(z, torch.tensor([0, 0, 1]), door_weight=2.0)), 4)
    0.6931
    """
    if logits.ndim != 2 or logits.shape[1] != 2:
        raise InvalidInputError(f"logits have shape {tuple(logits.shape)}, expected (N, 2)")
    if tuple(y.shape) != (logits.shape[0],):
        raise InvalidInputError(f"y has shape {tuple(y.shape)}, expected ({logits.shape[0]},)")
    if not door_weight > 0:
        raise InvalidInputError(f"door_weight is {door_weight}; it must be positive")
    weight = torch.tensor([1.0, float(door_weight)], dtype=logits.dtype, device=logits.device)
    return functional.cross_entropy(logits, y.long(), weight=weight)


def balanced_door_weight(y: Tensor) -> float:
    """``n_wall / n_door`` of the targets ``y`` (1.0 when there is no door or no wall)."""
    n_door = int((y == 1).sum())
    n_wall = int(y.numel()) - n_door
    if n_door == 0 or n_wall == 0:
        return 1.0
    return n_wall / n_door


def gcn_train_step(
    model: nn.Module,
    optimiser: torch.optim.Optimizer,
    batch: GraphTensors,
    door_weight: float | None = None,
) -> float:
    """One optimisation step of the door network on one batch of graphs.

    Parameters
    ----------
    model : maps a ``Batch`` to (N, 2) logits, e.g. :class:`DoorGCN`.
    optimiser : optimiser over ``model``'s parameters.
    batch : PyG ``Batch`` (or ``Data``) with node targets ``y`` (N,), 1 = door.
    door_weight : see :func:`door_loss`; None: :func:`balanced_door_weight` of this batch.

    Returns
    -------
    The batch loss before the step.
    """
    y = getattr(batch, "y", None)
    if not isinstance(y, Tensor):
        raise InvalidInputError("the batch has no targets y; pass y to door_graph_to_pyg")
    w = balanced_door_weight(y) if door_weight is None else door_weight
    model.train()
    optimiser.zero_grad(set_to_none=True)
    loss = door_loss(model(batch), y, w)
    loss.backward()  # type: ignore[no-untyped-call]
    optimiser.step()
    return float(loss.detach())
