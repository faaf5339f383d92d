"""The GPA's two message-passing layers (paper section 3.3.4): RAEdgeConv and EAGCN.

Both follow the paper's scheme h_v' = phi(h_v, AGG_{u in N(v)} psi(h_u, e_uv)) with a symmetric
aggregation, so they are equivariant to any node permutation, and both handle any graph or batch
of graphs (PyG convention: edge_index[0] = source j, edge_index[1] = destination i, messages
j -> i).
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn
from torch_geometric.nn import MessagePassing
from torch_geometric.nn.aggr import SoftmaxAggregation
from torch_geometric.utils import scatter


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers with ReLU between them (none after the last)."""
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers[:-1])


class RAEdgeConv(MessagePassing):
    r"""Relation-aware edge convolution: EdgeConv with edge features and softmax aggregation.

    .. math::
        m_{ij} = \mathrm{MLP}\big([x_i \,\|\, x_j - x_i \,\|\, e_{ij}]\big) \in \mathbb{R}^{F'}

        \alpha_{ij,c} = \frac{\exp(\tau_c\, m_{ij,c})}{\sum_{k \in \mathcal{N}(i)}
                        \exp(\tau_c\, m_{ik,c})}

        x_i' = W_r x_i + \sum_{j \in \mathcal{N}(i)} \alpha_{ij} \odot m_{ij}

    The temperature tau (one per output channel, learned, initially 1) moves the aggregation
    between mean (tau -> 0) and max (tau -> inf); that is PyG's ``SoftmaxAggregation(learn=True)``.
    The root term W_r x_i keeps a node without incoming edges (a lone camera) informative.

    Shapes: x [N, in_channels], edge_index [2, E], edge_attr [E, edge_dim] -> [N, out_channels].
    """

    def __init__(self, in_channels: int, out_channels: int, edge_dim: int,
                 hidden: int | None = None):
        super().__init__(aggr=SoftmaxAggregation(learn=True, channels=out_channels))
        hidden = hidden or out_channels
        self.in_channels, self.out_channels, self.edge_dim = in_channels, out_channels, edge_dim
        self.message_mlp = mlp([2 * in_channels + edge_dim, hidden, out_channels])
        self.root = nn.Linear(in_channels, out_channels, bias=False)

    def forward(self, x: torch.Tensor, edge_index: torch.Tensor,
                edge_attr: torch.Tensor) -> torch.Tensor:
        # The MLP's first layer W [x_i, x_j - x_i, e] = (W1 - W2) x_i + W2 x_j + W3 e, so it is
        # applied per node, not per edge: edges outnumber nodes ~100x in a dense 64 x 256 scene
        # (32k edges), where this halves the layer's time with the same function.
        first = self.message_mlp[0]
        w1, w2, w3 = first.weight.split([self.in_channels, self.in_channels, self.edge_dim], 1)
        m = self.propagate(edge_index, dst_part=F.linear(x, w1 - w2, first.bias),
                           src_part=F.linear(x, w2), edge_part=F.linear(edge_attr, w3))
        return m + self.root(x)

    def message(self, dst_part_i: torch.Tensor, src_part_j: torch.Tensor,
                edge_part: torch.Tensor) -> torch.Tensor:
        return self.message_mlp[2](self.message_mlp[1](dst_part_i + src_part_j + edge_part))

    def __repr__(self) -> str:
        return (f'{type(self).__name__}({self.in_channels}, {self.out_channels}, '
                f'edge_dim={self.edge_dim})')


class EAGCN(MessagePassing):
    r"""Edge-aware GCN: a GCN layer whose adjacency weights an MLP computes from each edge.

    .. math::
        w_{ij} = \sigma\big(\mathrm{MLP}([e_{ij} \,\|\, x_i \,\|\, x_j])\big) \in (0, 1)

        \hat d_i = 1 + \sum_{j \in \mathcal{N}(i)} w_{ij}

        x_i' = \frac{1}{\hat d_i}\, \Theta x_i
               + \sum_{j \in \mathcal{N}(i)} \frac{w_{ij}}{\sqrt{\hat d_i \hat d_j}}\, \Theta x_j + b

    i.e. Kipf & Welling's \hat D^{-1/2} (A + I) \hat D^{-1/2} X \Theta with the learned A_{ij} =
    w_{ij} in place of fixed 0/1 weights (self loops keep weight 1). The weights depend on the
    endpoints too, so A need not be symmetric; \hat d counts incoming weights. The sigmoid keeps
    every degree >= 1, so the normalisation never divides by zero.

    Shapes: x [N, in_channels], edge_index [2, E], edge_attr [E, edge_dim] -> [N, out_channels]
    (and the weights [E] with ``return_weights=True``).
    """

    def __init__(self, in_channels: int, out_channels: int, edge_dim: int,
                 hidden: int | None = None):
        super().__init__(aggr='add')
        hidden = hidden or out_channels
        self.in_channels, self.out_channels, self.edge_dim = in_channels, out_channels, edge_dim
        self.weight_mlp = mlp([edge_dim + 2 * in_channels, hidden, 1])
        self.lin = nn.Linear(in_channels, out_channels, bias=False)
        self.bias = nn.Parameter(torch.zeros(out_channels))

    def edge_weights(self, x: torch.Tensor, edge_index: torch.Tensor,
                     edge_attr: torch.Tensor) -> torch.Tensor:
        """w [E]. The MLP's first layer is split into its edge and per-node parts (as in
        RAEdgeConv), so endpoint features cost one projection per node."""
        src, dst = edge_index
        first, act, last = self.weight_mlp
        we, wi, wj = first.weight.split([self.edge_dim, self.in_channels, self.in_channels], 1)
        z = F.linear(edge_attr, we, first.bias) + F.linear(x, wi)[dst] + F.linear(x, wj)[src]
        return torch.sigmoid(last(act(z))).squeeze(-1)

    def forward(self, x: torch.Tensor, edge_index: torch.Tensor, edge_attr: torch.Tensor,
                return_weights: bool = False):
        w = self.edge_weights(x, edge_index, edge_attr)
        src, dst = edge_index
        deg = 1.0 + scatter(w, dst, dim=0, dim_size=x.size(0), reduce='sum')
        inv_sqrt = deg.rsqrt()
        norm = inv_sqrt[src] * w * inv_sqrt[dst]
        h = self.lin(x)
        out = self.propagate(edge_index, x=h, norm=norm) + h / deg.unsqueeze(-1) + self.bias
        return (out, w) if return_weights else out

    def message(self, x_j: torch.Tensor, norm: torch.Tensor) -> torch.Tensor:
        return norm.unsqueeze(-1) * x_j

    def __repr__(self) -> str:
        return (f'{type(self).__name__}({self.in_channels}, {self.out_channels}, '
                f'edge_dim={self.edge_dim})')
