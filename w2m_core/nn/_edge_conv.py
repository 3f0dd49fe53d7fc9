"""The edge-conditioned convolution of the door network, computed once per distinct edge feature.

References
----------
Simonovsky and Komodakis, "Dynamic Edge-Conditioned Filters in Convolutional Neural Networks on
Graphs", CVPR 2017.

Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 4.2 and 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from w2m_core.errors import InvalidInputError


@dataclass(frozen=True, slots=True, eq=False)
class EdgeGroups:
    """A graph's edges grouped by their distinct feature rows (shared by every convolution of a network).

    Attributes
    ----------
    rows : (U, F) the distinct edge feature rows.
    order : (E,) the edges sorted by group (stable).
    counts : edges per group, in group order.
    """

    rows: Tensor
    order: Tensor
    counts: list[int]


def edge_groups(edge_attr: Tensor) -> EdgeGroups:
    """Group (E, F) edge features by distinct row (:class:`EdgeGroups`).

    Two float32 features (the door graph's) are grouped by one 64-bit key of their bits, which
    sorts far faster than rows; rows that differ only in the sign of a zero then form two groups of
    equal filters, which changes nothing computed.
    """
    if edge_attr.dtype == torch.float32 and edge_attr.ndim == 2 and edge_attr.shape[1] == 2:
        bits = edge_attr.contiguous().view(torch.int32).to(torch.int64)
        key = (bits[:, 0] << 32) | (bits[:, 1] & 0xFFFFFFFF)
        _, group = torch.unique(key, return_inverse=True)
    else:
        _, group = torch.unique(edge_attr, dim=0, return_inverse=True)
    order = torch.argsort(group, stable=True)
    counts = torch.bincount(group)
    first = order[torch.cumsum(counts, 0) - counts]  # one edge of each group
    return EdgeGroups(edge_attr[first], order, counts.tolist())


class EdgeConditionedConv(nn.Module):
    r"""Edge-conditioned convolution with mean aggregation (PyG's ``NNConv(aggr="mean")``).

    .. math:: x'_i = \Theta x_i + b + \frac{1}{|N(i)|} \sum_{j \in N(i)} h_\Theta(e_{j,i})\, x_j

    The same function, parameters and parameter names as PyTorch Geometric's ``NNConv`` (``nn``,
    ``lin``, ``bias``; so ``NNConv`` state dicts load unchanged), computed in another order.
    ``NNConv`` runs the filter network on every edge and multiplies by an ``(E, in, out)`` filter
    tensor (64 KiB per edge for 128 x 128). The door graph's edges carry few distinct features:
    two along the loop (collinear, corner) and one per distance across the room. So the filter
    network runs once per distinct feature row, and the messages of the edges that share a filter
    are one matrix product: the cost and memory grow with the distinct features, not the edges.
    It needs no PyTorch Geometric, so planning does not import it.

    Parameters
    ----------
    in_channels, out_channels : node feature widths before and after.
    filter_net : maps (U, n_edge) edge features to (U, in * out) flattened filters.

    Shape:
        - x: :math:`(N, C_{in})`, edge_index: :math:`(2, E)` (source, target), edge_attr:
          :math:`(E, F_{edge})`. Output: :math:`(N, C_{out})`; a node with no incoming edge gets
          :math:`\Theta x_i + b` alone.

    Examples
    --------
    >>> conv = EdgeConditionedConv(3, 2, nn.Linear(1, 6))
    >>> x = torch.ones(2, 3); ei = torch.tensor([[0, 1], [1, 0]]); ea = torch.zeros(2, 1)
    >>> conv(x, ei, ea).shape
    torch.Size([2, 2])
    """

    def __init__(self, in_channels: int, out_channels: int, filter_net: nn.Module) -> None:
        super().__init__()
        if in_channels < 1 or out_channels < 1:
            raise InvalidInputError(f"channels must be positive; got {in_channels} -> {out_channels}")
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.nn = filter_net
        self.lin = nn.Linear(in_channels, out_channels, bias=False)
        self.bias = nn.Parameter(torch.zeros(out_channels))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Initialise as ``NNConv`` does, drawing the same random numbers in the same order."""
        for layer in self.nn.children():
            if isinstance(layer, nn.Linear):
                layer.reset_parameters()
        bound = 1.0 / math.sqrt(self.in_channels)  # PyG's "uniform" initialiser of the root weight
        with torch.no_grad():
            self.lin.weight.uniform_(-bound, bound)
            self.bias.zero_()

    def forward(
        self, x: Tensor, edge_index: Tensor, edge_attr: Tensor, groups: EdgeGroups | None = None
    ) -> Tensor:
        """The convolved node features (see the class docstring for shapes).

        ``groups``: ``edge_groups(edge_attr)``, when several convolutions read the same graph.
        """
        n = x.shape[0]
        out: Tensor = self.lin(x) + self.bias
        if edge_index.shape[1] == 0:
            return out
        g = edge_groups(edge_attr) if groups is None else groups
        src, dst = edge_index[0], edge_index[1]
        order = g.order
        filters = self.nn(g.rows).view(-1, self.in_channels, self.out_channels)  # (U, in, out)
        chunks = torch.split(x[src[order]], g.counts)  # the edges of each distinct filter, together
        messages = torch.cat([chunk @ filters[u] for u, chunk in enumerate(chunks)])
        total = torch.zeros(n, self.out_channels, dtype=x.dtype, device=x.device)
        total.index_add_(0, dst[order], messages)
        degree = torch.bincount(dst, minlength=n).clamp_(min=1).to(x.dtype)
        mean: Tensor = total / degree[:, None]
        return out + mean

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, aggr=mean"
