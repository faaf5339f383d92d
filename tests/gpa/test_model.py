"""GpaNet and the joint-action helpers: variable sizes in one batch, batch == per graph, target
permutation equivariance, the mask in choices and probabilities, eq. 11-12, gradients."""
import math

import pytest
import torch
from torch_geometric.data import Batch

from gpa.scenes import DEG, head, planner_input, random_scene
from ptz_common.head import STATUS_FAULT
from ptz_gpa_node.graph import GraphConfig, build_graph
from ptz_gpa_node.model import (NO_TARGET, GpaNet, GpaNetConfig, greedy_choice, joint_q,
                                max_joint_q, probabilities, q_matrices)
from ptz_gpa_node.observation import GlobalTarget

SIZES = ((1, 0), (3, 4), (8, 16))


@pytest.fixture(scope='module')
def net():
    torch.manual_seed(0)
    return GpaNet().eval()


def graphs(sizes=SIZES, seed=0):
    return [build_graph(*random_scene(c, t, seed=seed + k)) for k, (c, t) in enumerate(sizes)]


def test_variable_sizes_in_one_batch_match_per_graph(net):
    gs = graphs()
    b = Batch.from_data_list(gs)
    with torch.no_grad():
        q = net(b)
        mats = q_matrices(q, b)
        assert [m.shape for m in mats] == [(1, 0), (3, 4), (8, 16)]
        for g, m in zip(gs, mats):
            alone = q_matrices(net(g), g)[0]
            assert torch.equal(torch.isinf(alone), ~g.mask_matrix())
            assert torch.allclose(m, alone, atol=1e-5)
        chosen, _ = greedy_choice(q, b)
        per_graph = torch.cat([greedy_choice(net(g), g)[0] for g in gs])
        assert torch.equal(chosen, per_graph)
        assert torch.allclose(max_joint_q(q, b), torch.cat([max_joint_q(net(g), g) for g in gs]),
                              atol=1e-5)


def test_shuffling_targets_permutes_the_columns(net):
    inp, targets = random_scene(5, 10, seed=7)
    perm = torch.randperm(10, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        g, gp = build_graph(inp, targets), build_graph(inp, [targets[k] for k in perm])
        q, qp = q_matrices(net(g), g)[0], q_matrices(net(gp), gp)[0]
    assert torch.equal(gp.target_ids, g.target_ids[perm])
    assert torch.allclose(qp, q[:, perm], atol=1e-5)


def test_choices_and_probabilities_respect_the_mask(net):
    # cam0 pans only +-30 deg about +y, cam3 is faulted (no feasible target), targets up to
    # 500 m deep (beyond max_range for some cameras).
    inp, targets = random_scene(4, 12, seed=11)
    heads = [c.head for c in inp.cameras]
    heads[0] = head(0, heads[0].mount_x, pan_min=-30 * DEG, pan_max=30 * DEG)
    heads[3] = head(3, heads[3].mount_x, status=STATUS_FAULT)
    far = [GlobalTarget(50 + k, 'person', True, (-200.0 + 130 * k, 360.0 + 40 * k))
           for k in range(4)]
    g = build_graph(planner_input(heads), targets + far)
    m = g.mask_matrix()
    assert not m.all() and not m[3].any() and not m[0].all()
    with torch.no_grad():
        q = net(g)
        chosen, value = greedy_choice(q, g)
        p = q_matrices(probabilities(q, g), g)[0]
    qm = q_matrices(q, g)[0]
    for c in range(4):
        if m[c].any():
            assert m[c, chosen[c]] and chosen[c] == int(torch.argmax(qm[c]))
            assert value[c] == pytest.approx(float(qm[c, chosen[c]]))
            assert float(p[c].sum()) == pytest.approx(1.0, abs=1e-6)
        else:
            assert chosen[c] == NO_TARGET and value[c] == 0 and float(p[c].sum()) == 0
    assert bool((p[~m] == 0).all()) and bool((p[m] > 0).all())
    # The probabilities are eq. 5's softmax over the feasible targets.
    row = qm[1][m[1]]
    assert torch.allclose(p[1][m[1]], torch.softmax(row, 0), atol=1e-6)


def test_greedy_never_picks_an_infeasible_target_even_when_its_raw_score_is_best():
    inp, targets = random_scene(3, 6, seed=2)
    g = build_graph(inp, targets, GraphConfig(max_range=180.0))
    assert not g.feasible.all()
    raw = torch.where(g.feasible, torch.zeros(g.feasible.shape), torch.full(g.feasible.shape, 9.0))
    chosen, _ = greedy_choice(raw, g)
    m = g.mask_matrix()
    assert all(m[c, t] for c, t in enumerate(chosen.tolist()) if t != NO_TARGET)


def test_joint_q_is_the_mean_over_choosing_cameras(net):
    gs = graphs(((3, 4), (1, 0), (8, 16)), seed=4)
    b = Batch.from_data_list(gs)
    with torch.no_grad():
        q = net(b)
    mats = q_matrices(q, b)
    chosen, _ = greedy_choice(q, b)
    # Leave camera 1 of graph 0 out (a busy LEA), pick a different feasible target elsewhere.
    picks = chosen.clone()
    picks[1] = NO_TARGET
    m2 = gs[2].mask_matrix()
    c2 = 4 + int(m2.any(1).nonzero()[0])
    picks[c2] = int(m2[c2 - 4].nonzero()[-1])
    got = joint_q(q, picks, b)
    expect = []
    for k, (m, cams) in enumerate(zip(mats, ((0, 3), (3, 4), (4, 12)))):
        vals = [float(m[c - cams[0], picks[c]]) for c in range(*cams) if picks[c] != NO_TARGET]
        expect.append(sum(vals) / len(vals) if vals else 0.0)
    assert got.tolist() == pytest.approx(expect, abs=1e-5)
    assert got[1] == 0                                              # no targets: Q 0
    # eq. 12: the joint max is the mean of the per-camera maxima.
    best = [float(torch.stack([r.max() for r in m if torch.isfinite(r).any()]).mean())
            if m.numel() and torch.isfinite(m).any() else 0.0 for m in mats]
    assert max_joint_q(q, b).tolist() == pytest.approx(best, abs=1e-5)
    bad = chosen.clone()
    bad[0] = 99
    with pytest.raises(ValueError):
        joint_q(q, bad, b)
    infeasible = (~gs[2].mask_matrix()).nonzero()[0].tolist()
    bad = chosen.clone()
    bad[4 + infeasible[0]] = infeasible[1]
    with pytest.raises(ValueError):
        joint_q(q, bad, b)


def test_dqn_loss_gradient_reaches_every_parameter():
    torch.manual_seed(5)
    net = GpaNet()
    b = Batch.from_data_list(graphs(((3, 4), (8, 16), (1, 0), (5, 7)), seed=9))
    q = net(b)
    chosen, _ = greedy_choice(q, b)
    y = torch.rand(4)
    loss = torch.nn.functional.smooth_l1_loss(joint_q(q, chosen, b), y)     # eq. 13-14
    loss = loss + probabilities(q, b).square().sum()                        # and eq. 5's path
    loss.backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and bool(torch.isfinite(p.grad).all()), name
        assert p.grad.abs().sum() > 0, name


def test_small_network_and_config_follows_the_graph_classes():
    net = GpaNet()
    assert sum(p.numel() for p in net.parameters()) < 100_000
    cfg = GraphConfig(classes=('person', 'car', 'truck', 'bus'))
    big = GpaNet(GpaNetConfig.for_graph(cfg, hidden=32))
    g = build_graph(*random_scene(3, 4, seed=0), cfg)
    assert big(g).shape == (12,)
    assert math.isfinite(float(big(g)[g.feasible].sum()))
