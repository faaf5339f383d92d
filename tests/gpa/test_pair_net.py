"""The pair head (issue 22): pair features from the head model, the PairNet's shapes (PyG
layer convention: one test of every output's shape on a batch of graphs of different sizes),
its weights file, and a planner with it deciding jointly with a stay choice."""
import math

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from gpa.scenes import head, planner_input, random_scene, sighting
from ptz_common import defaults
from ptz_gpa_node.graph import GraphConfig, build_graph
from ptz_gpa_node.model import NO_TARGET, q_matrices
from ptz_gpa_node.observation import LEA_ENHANCING, GlobalTarget, LeaReport
from ptz_gpa_node.pair_net import PairNet, PairNetConfig
from ptz_gpa_node.pairs import PAIR_FEATURES, pair_features
from ptz_gpa_node.planner import GpaPlanner, PlannerConfig, load_planner, make_net, save_planner

F = {name: k for k, name in enumerate(PAIR_FEATURES)}


def two_by_two():
    """cam0 at x = 0 (zoom_max 30), cam1 at x = 300 (a 4x lens); t0 at (0, 100) seen by cam0,
    t1 at (300, 900) moving at 5 m/s across cam1's view, worked on by cam1's LEA."""
    heads = [head(0, 0.0), head(1, 300.0, zoom_max=4.0)]
    t0 = GlobalTarget(0, 'person', True, (0.0, 100.0), sightings=(sighting(heads[0], (0.0, 100.0), 0.7),))
    t1 = GlobalTarget(1, 'vehicle', True, (300.0, 900.0), velocity=(5.0, 0.0), last_seen=-4.0)
    leas = [LeaReport(), LeaReport(state=LEA_ENHANCING, target_id=1)]
    return planner_input(heads, leas), [t0, t1], heads


def test_pair_features_follow_the_head_model():
    inp, targets, heads = two_by_two()
    cfg = GraphConfig()
    x = pair_features(inp, targets, cfg).reshape(2, 2, -1)
    assert x.dtype == np.float32 and np.isfinite(x).all()
    # cam0 -> t1: pan from 0 (facing +y) to atan2(900, 300) from +y, at 10 deg/s.
    pan_need = math.atan2(900.0, 300.0) - math.pi / 2
    tilt_need = math.atan2(-heads[0].mount_z, math.hypot(300.0, 900.0))
    slew = max(abs(pan_need) / defaults.MAX_PAN_RATE, abs(tilt_need - heads[0].tilt) / defaults.MAX_TILT_RATE)
    assert x[0, 1, F['slew_s']] == pytest.approx(slew / 10.0, rel=1e-5)
    # Reach: t1 at 949 m needs ~95x: beyond both lenses, more so for the 4x one; t0 is in reach.
    assert x[0, 0, F['reach']] < 0 < x[0, 1, F['reach']] < x[1, 1, F['reach']]
    assert x[1, 1, F['reach']] == pytest.approx(math.log10(math.hypot(0, 900) / 40.0), rel=1e-5)
    # cam0 sees t0 in view; t1 moves across cam1's line of sight (5 m/s at 900 m).
    assert x[0, 0, F['sighted']] == 1 and x[0, 0, F['sight_conf']] == pytest.approx(0.7)
    assert x[0, 0, F['in_fov']] == 1 and x[0, 1, F['sighted']] == 0
    assert x[1, 1, F['angular_rate']] == pytest.approx(5.0 / 900.0, rel=1e-5)
    assert x[1, 1, F['radial']] == pytest.approx(0.0, abs=1e-6) and x[1, 1, F['speed']] == pytest.approx(0.5)
    assert x[1, 1, F['age']] == pytest.approx(0.4)
    # cam1's LEA works on t1: "mine" for cam1, "others" for cam0.
    assert x[1, 1, F['mine']] == 1 and x[0, 1, F['mine']] == 0
    assert x[0, 1, F['others']] == pytest.approx(1 / cfg.count_scale) and x[1, 1, F['others']] == 0
    g = build_graph(inp, targets, cfg)
    assert torch.equal(g.pair_x, torch.from_numpy(x.reshape(4, -1)))


def test_pair_features_are_finite_for_unknown_positions_and_empty_scenes():
    inp, targets = random_scene(5, 9, seed=2, unknown=0.6)
    assert np.isfinite(pair_features(inp, targets, GraphConfig())).all()
    assert pair_features(inp, [], GraphConfig()).shape == (0, len(PAIR_FEATURES))


def test_pair_net_shapes_on_a_batch_of_sizes():
    torch.manual_seed(0)
    graphs = [build_graph(*random_scene(c, t, seed=c)) for c, t in ((1, 0), (3, 4), (8, 16))]
    b = Batch.from_data_list(graphs)
    net = PairNet(PairNetConfig.for_graph(GraphConfig(), hidden=16, pair_hidden=32))
    q, stay = net.values(b)
    assert q.shape == (b.pair_cam.numel(),) == (0 + 12 + 128,) and stay.shape == (12,)
    assert torch.isinf(q[~b.feasible]).all() and torch.isfinite(q[b.feasible]).all()
    assert torch.isfinite(stay).all()
    # A graph's scores do not depend on the other graphs of its batch.
    q1, stay1 = net.values(graphs[1])
    assert torch.allclose(q[0:12][graphs[1].feasible], q1[graphs[1].feasible], atol=1e-5)
    assert torch.allclose(stay[1:4], stay1, atol=1e-5)
    assert torch.equal(net(b), q)
    # The factored first layer is the MLP on each pair's concatenation.
    with torch.no_grad():
        cam, tgt = net.embed(b)
        q_cat = net.pair_mlp(torch.cat([cam[b.pair_cam], tgt[b.pair_tgt], b.pair_x], -1)).squeeze(-1)
    assert torch.allclose(q[b.feasible], q_cat[b.feasible], atol=1e-5)


def test_pair_weights_round_trip_and_a_planner_decides_jointly_with_stay(tmp_path):
    torch.manual_seed(1)
    cfg = PlannerConfig()
    planner = GpaPlanner(make_net('pair', cfg, {'pair_hidden': 48}), cfg)
    save_planner(tmp_path / 'pair.pt', planner)
    loaded = load_planner(tmp_path / 'pair.pt')
    assert isinstance(loaded.net, PairNet) and loaded.net.cfg.pair_hidden == 48
    inp, targets = random_scene(6, 4, seed=3)
    inp = planner_input([c.head for c in inp.cameras])      # every LEA free
    for p in (planner, loaded):
        p.reset()
    g = planner.observe(inp)
    d, d2 = planner.decide(g, 1), loaded.decide(loaded.observe(inp), 1)
    assert d.choice.tolist() == d2.choice.tolist()
    with torch.no_grad():
        q, stay = planner.net.values(g)
    qm, mask = q_matrices(q, g)[0].numpy(), g.mask_matrix().numpy()
    for c, k in enumerate(d.choice.tolist()):
        if k == NO_TARGET:      # stayed: staying beat every feasible target, or nothing feasible
            assert not mask[c].any() or stay[c] >= np.where(mask[c], qm[c], -np.inf).max() or \
                any(d.choice[o] == np.argmax(np.where(mask[c], qm[c], -np.inf)) for o in range(6) if o != c)
        else:
            assert mask[c, k]
    # The stay score decides: pushed high, every camera stays; pushed low, none does.
    with torch.no_grad():
        planner.net.stay_mlp[-1].bias.fill_(1e4)
    assert all(k == NO_TARGET for k in planner.decide(g, 2).choice.tolist())
    with torch.no_grad():
        planner.net.stay_mlp[-1].bias.fill_(-1e4)
    chosen = planner.decide(g, 3).choice.tolist()
    assert all(k != NO_TARGET for c, k in enumerate(chosen) if mask[c].any())


def test_the_prior_is_the_hungarian_cost_and_an_untrained_prior_net_decides_as_hungarian():
    """pair_net's prior: -T x score = pairs.HungarianCost (hungarian_costs) on every feasible pair of
    a free camera, and with its heads at zero the planner's decoding picks Hungarian's
    assignment (the scenes' targets are given, so the decoding is called as GpaPlanner calls it)."""
    from ptz_gpa_node.assignments import locked
    from ptz_gpa_node.decoding import joint_choice_with_stay, optimal_choice
    from ptz_lab.baselines import hungarian_costs
    cfg = PlannerConfig()
    torch.manual_seed(0)
    net = make_net('pair', cfg, {'prior': True})
    plain = make_net('pair', cfg)
    checked = same = 0
    for seed in range(12):
        inp, targets = random_scene(4, 6, seed=seed, unknown=0.3)
        g = build_graph(inp, targets, cfg.graph)
        mask = g.mask_matrix().numpy()
        free = ~np.array(locked(inp), dtype=bool)
        with torch.no_grad():
            q, stay = net.values(g)
        q = q_matrices(q, g)[0].numpy()
        cost = hungarian_costs(inp, targets, mask, graph=cfg.graph)
        rows = mask & free[:, None] & (cost < 1e8)
        assert np.allclose(-q[rows] * net.cfg.prior_temperature, cost[rows], rtol=1e-5, atol=1e-4)
        assert torch.allclose(stay, torch.full_like(stay, -70.0 / net.cfg.prior_temperature))
        checked += int(rows.sum())
        got = joint_choice_with_stay(q, stay.numpy(), mask, free)   # GpaPlanner's decoding
        want = optimal_choice(cost, mask, free)
        want[~free] = NO_TARGET
        same += int(np.array_equal(got, want))
        with torch.no_grad():                 # without the prior the same init is not Hungarian
            assert not rows.any() or not np.allclose(q_matrices(plain.values(g)[0], g)[0].numpy()[rows], q[rows])
    assert checked > 50 and same == 12, (checked, same)
