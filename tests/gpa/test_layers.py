"""layers: RAEdgeConv and EAGCN shapes (PyG style), their formulas against dense hand
computations, node-permutation equivariance and gradients."""
import pytest
import torch

from ptz_gpa_node.layers import EAGCN, RAEdgeConv


def tiny(n=6, e=14, fin=8, edim=3, seed=0):
    gen = torch.Generator().manual_seed(seed)
    x = torch.randn(n, fin, generator=gen)
    # Distinct (src, dst) pairs without self loops; node n-1 gets no incoming edge.
    pairs = [(s, d) for s in range(n) for d in range(n - 1) if s != d]
    pick = torch.randperm(len(pairs), generator=gen)[:e]
    edge_index = torch.tensor([pairs[k] for k in pick]).T
    return x, edge_index, torch.randn(e, edim, generator=gen)


@pytest.mark.parametrize('layer_type', [RAEdgeConv, EAGCN])
def test_shapes(layer_type):
    torch.manual_seed(0)
    x, ei, ea = tiny()
    layer = layer_type(8, 16, edge_dim=3)
    assert layer(x, ei, ea).shape == (6, 16)
    assert layer(x, ei[:, :0], ea[:0]).shape == (6, 16)            # no edges at all
    assert layer(x[:0], ei[:, :0], ea[:0]).shape == (0, 16)        # no nodes
    assert '(8, 16, edge_dim=3)' in repr(layer)


def test_raedgeconv_is_softmax_weighted_messages_plus_root():
    torch.manual_seed(1)
    x, ei, ea = tiny()
    layer = RAEdgeConv(8, 4, edge_dim=3)
    with torch.no_grad():
        layer.aggr_module.t.fill_(2.5)       # a non-trivial temperature
    out = layer(x, ei, ea)
    src, dst = ei
    m = layer.message_mlp(torch.cat([x[dst], x[src] - x[dst], ea], -1))
    expect = layer.root(x).clone()
    for i in range(x.shape[0]):
        mi = m[dst == i]
        if len(mi):
            alpha = torch.softmax(2.5 * mi, dim=0)                 # per channel, over neighbours
            expect[i] += (alpha * mi).sum(0)
    assert torch.allclose(out, expect, atol=1e-5)
    assert torch.allclose(out[5], layer.root(x)[5])                # isolated: root term only


def test_eagcn_is_normalised_weighted_adjacency():
    torch.manual_seed(2)
    x, ei, ea = tiny()
    layer = EAGCN(8, 4, edge_dim=3)
    with torch.no_grad():
        layer.bias.uniform_()
    out, w = layer(x, ei, ea, return_weights=True)
    assert w.shape == (ei.shape[1],) and bool(((w > 0) & (w < 1)).all())
    direct = torch.sigmoid(layer.weight_mlp(torch.cat([ea, x[ei[1]], x[ei[0]]], -1))).squeeze(-1)
    assert torch.allclose(w, direct, atol=1e-6)            # w_ij = sigma(MLP([e_ij, x_i, x_j]))
    a = torch.eye(6)
    a[ei[1], ei[0]] = w                     # row i: weights of messages into i
    d = a.sum(1).rsqrt()
    expect = (d[:, None] * a * d[None]) @ layer.lin(x) + layer.bias
    assert torch.allclose(out, expect, atol=1e-5)
    # The weights come from the edge features: change one edge's attribute, its weight moves.
    ea2 = ea.clone()
    ea2[0] += 3.0
    w2 = layer.edge_weights(x, ei, ea2)
    assert not torch.isclose(w2[0], w[0]) and torch.allclose(w2[1:], w[1:])


@pytest.mark.parametrize('layer_type', [RAEdgeConv, EAGCN])
def test_node_permutation_equivariance(layer_type):
    torch.manual_seed(3)
    x, ei, ea = tiny()
    layer = layer_type(8, 16, edge_dim=3)
    perm = torch.randperm(6)                 # new node k is old node perm[k]
    inv = torch.argsort(perm)
    edge_perm = torch.randperm(ei.shape[1])  # edge order must not matter either
    out = layer(x[perm], inv[ei][:, edge_perm], ea[edge_perm])
    assert torch.allclose(out, layer(x, ei, ea)[perm], atol=1e-5)


@pytest.mark.parametrize('layer_type', [RAEdgeConv, EAGCN])
def test_gradients_reach_every_parameter_and_the_inputs(layer_type):
    torch.manual_seed(4)
    x, ei, ea = tiny()
    x.requires_grad_(True)
    ea.requires_grad_(True)
    layer = layer_type(8, 16, edge_dim=3)
    layer(x, ei, ea).square().sum().backward()
    for name, p in layer.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name
    assert x.grad.abs().sum() > 0 and ea.grad.abs().sum() > 0
