"""The table 3 MLP ablation: the GNN's interface (flat pair Q, the mask), fixed slots, the
flattened input carrying what the GNN's camera-target edges carry, and save / load."""
import pytest
import torch
from torch_geometric.data import Batch

from gpa.scenes import random_scene
from ptz_gpa_node.graph import CAM_TARGET, EDGE_FEATURES, build_graph
from ptz_gpa_node.mlp_net import PAIR_FEATURES, MlpNet, MlpNetConfig
from ptz_gpa_node.model import joint_q, max_joint_q, q_matrices
from ptz_gpa_node.planner import GpaPlanner, PlannerConfig, load_planner, make_net, save_planner


@pytest.fixture(scope='module')
def net():
    torch.manual_seed(0)
    return MlpNet(MlpNetConfig(max_cameras=3, max_targets=6)).eval()


def graphs():
    return [build_graph(*random_scene(c, t, seed=s)) for s, (c, t) in enumerate(((3, 4), (2, 6), (3, 2), (1, 0)))]


def test_shapes_and_mask_match_the_gnn_layout(net):
    gs = graphs()
    b = Batch.from_data_list(gs)
    with torch.no_grad():
        q = net(b)
        assert q.shape == (b.pair_cam.numel(),)
        assert torch.equal(torch.isinf(q), ~b.feasible)
        for g, m in zip(gs, q_matrices(q, b)):
            alone = q_matrices(net(g), g)[0]
            assert m.shape == alone.shape == (int(g.num_cams), int(g.num_tgts))
            assert torch.allclose(m, alone, atol=1e-5)     # batching does not mix graphs
        assert torch.isfinite(max_joint_q(q, b)).all()
    assert net.flatten(b).shape == (len(gs), net.cfg.input_size)


def test_input_is_padded_per_slot_and_carries_the_pair_geometry(net):
    g = build_graph(*random_scene(2, 3, seed=4))
    v = net.flatten(g)[0]
    cfg = net.cfg
    C, T = cfg.max_cameras, cfg.max_targets
    cam = v[:C * (cfg.cam_dim + 1)].view(C, -1)
    assert torch.equal(cam[:2, :-1], g.cam_x) and cam[:2, -1].tolist() == [1.0, 1.0]
    assert torch.count_nonzero(cam[2]) == 0                  # the empty third camera slot
    off = C * (cfg.cam_dim + 1)
    tgt = v[off:off + T * (cfg.tgt_dim + 1)].view(T, -1)
    assert torch.equal(tgt[:3, :-1], g.tgt_x) and torch.count_nonzero(tgt[3:]) == 0
    pair = v[off + T * (cfg.tgt_dim + 1):].view(C, T, -1)
    assert torch.equal(pair[:2, :3, -1], g.mask_matrix().float())
    # every camera -> target edge's attributes sit in its (camera, target) cell
    src, dst = g.edge_index
    cols = [EDGE_FEATURES.index(n) for n in PAIR_FEATURES]
    C_real = int(g.num_cams)
    for e in torch.nonzero((g.edge_type == CAM_TARGET) & (src < C_real)).flatten().tolist():
        c, t = int(src[e]), int(dst[e]) - C_real
        assert torch.equal(pair[c, t, :-1], g.edge_attr[e, cols])


def test_targets_beyond_the_slots_are_never_chosen_and_cameras_beyond_are_an_error():
    net = MlpNet(MlpNetConfig(max_cameras=3, max_targets=2))
    g = net.restrict(build_graph(*random_scene(3, 5, seed=1)))
    assert not g.mask_matrix()[:, 2:].any()
    q = net(g)
    assert torch.equal(torch.isinf(q), ~g.feasible)
    with pytest.raises(ValueError, match='4 cameras'):
        net(build_graph(*random_scene(4, 2, seed=2)))


def test_dqn_loss_gradient_reaches_every_parameter(net):
    b = Batch.from_data_list(graphs()[:3])
    m = MlpNet(net.cfg)
    from ptz_gpa_node.model import greedy_choice
    chosen, _ = greedy_choice(m(b), b)
    joint_q(m(b), chosen, b).sum().backward()
    assert all(p.grad is not None and torch.count_nonzero(p.grad) > 0 for p in m.parameters())


def test_save_and_load_round_trip(tmp_path):
    torch.manual_seed(1)
    cfg = PlannerConfig()
    p = GpaPlanner(make_net('mlp', cfg, {'hidden': 32}), cfg)
    save_planner(tmp_path / 'mlp.pt', p)
    back = load_planner(tmp_path / 'mlp.pt')
    assert isinstance(back.net, MlpNet) and back.net.cfg == p.net.cfg
    g = build_graph(*random_scene(3, 4, seed=3))
    with torch.no_grad():
        assert torch.equal(back.net(g), p.net(g))
    with pytest.raises(ValueError, match='architecture'):
        make_net('transformer', cfg)
