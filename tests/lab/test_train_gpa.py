"""The GPA's DQN: batch collation, one gradient step, and a tiny end-to-end run of train_gpa."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from ptz_gpa_node.graph import build_graph
from ptz_gpa_node.model import GpaNet, GpaNetConfig, greedy_choice, joint_q
from ptz_gpa_node.planner import GpaPlanner, load_planner
from ptz_lab.replay import ReplayMemory, collate

from gpa.scenes import random_scene

MODEL_FIELDS = ('edge_index', 'edge_attr', 'cam_x', 'tgt_x', 'cam_node', 'tgt_node', 'cam_graph',
                'tgt_graph', 'pair_cam', 'pair_tgt', 'feasible', 'cam_ntgt', 'num_cams',
                'num_tgts', 'pair_x', 'batch', 'ptr')


def graphs(n=12):
    sizes = [(1, 0), (3, 4), (3, 2), (8, 16), (2, 5)]
    out = []
    for k in range(n):
        c, t = sizes[k % len(sizes)]
        inp, targets = random_scene(c, t, seed=k)
        out.append(build_graph(inp, targets))
    return out


def test_collate_equals_pyg_batch():
    gs = graphs()
    a, b = Batch.from_data_list(gs), collate(gs)
    for key in MODEL_FIELDS:
        assert torch.equal(a[key], b[key]), key
    assert a.num_graphs == b.num_graphs and a.num_nodes == b.num_nodes
    torch.manual_seed(0)
    net = GpaNet(GpaNetConfig())
    with torch.no_grad():
        assert torch.equal(net(a), net(b))
    with pytest.raises(ValueError, match='no graphs'):
        collate([])


def test_dqn_step_lowers_the_loss_on_a_fixed_batch():
    """Eq. 11-14 on one fixed batch: repeated steps fit the Bellman targets (the update is wired
    to the right Q entries; a wrong gather or a detached loss would not move it)."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    gs = graphs(16)
    mem = ReplayMemory(100)
    net = GpaNet(GpaNetConfig())
    for g, g2 in zip(gs, gs[1:] + gs[:1]):
        with torch.no_grad():
            choice, _ = greedy_choice(net(g), g)
        mem.add(g, choice, float(rng.uniform()), g2, bool(rng.uniform() < 0.3))
    g, chosen, r, g2, term = mem.sample(len(mem), np.random.default_rng(1))
    target = GpaNet(GpaNetConfig())
    target.load_state_dict(net.state_dict())
    with torch.no_grad():
        from ptz_gpa_node.model import max_joint_q
        y = r + 0.9 * (1 - term) * max_joint_q(target(g2), g2)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    losses = []
    for _ in range(60):
        loss = torch.nn.functional.smooth_l1_loss(joint_q(net(g), chosen, g), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.2 * losses[0]


def test_train_gpa_end_to_end(tmp_path):
    from ptz_lab.train_gpa import Args, train
    out = tmp_path / 'run'
    log = train(Args(seed=3, episodes=3, batch_size=4, buffer_size=50, learning_starts=4, eval_every=2, eval_episodes=1,
                     features=False, out_dir=str(out)))
    assert (out / 'curve.png').stat().st_size > 10_000
    saved = json.loads((out / 'log.json').read_text())
    assert len(saved['episodes']) == 3 and saved['planner_steps'] >= 3
    assert all(0.0 <= e['vera'] <= 1.0 for e in saved['episodes'])
    assert saved['command'].startswith('train_gpa --seed 3')
    assert any(e['loss'] is not None for e in saved['episodes'])
    assert [v['episode'] for v in saved['validation']] == [0, 1] and saved['cpu_s'] > 0
    planner = load_planner(out / 'gpa.pt')
    assert isinstance(planner, GpaPlanner)
    for a, b in zip(planner.net.state_dict().values(), torch.load(out / 'gpa.pt')['state_dict'].values()):
        assert torch.equal(a, b)
    assert log['wall_s'] > 0


def test_bad_arguments_are_refused(capsys):
    from ptz_lab.train_gpa import main
    with pytest.raises(SystemExit) as e:
        main(['--suite', 'nowhere'])
    assert e.value.code == 2
    assert 'suite' in capsys.readouterr().err


def test_train_gpa_is_reproducible_for_a_seed(tmp_path):
    """The shipped curves are reproducible: the same seed gives the same episodes and weights."""
    from ptz_lab.train_gpa import Args, train
    runs = []
    for k in range(2):
        log = train(Args(seed=5, episodes=3, batch_size=4, buffer_size=50, learning_starts=4,
                         eval_every=0, features=False, out_dir=str(tmp_path / f'r{k}')))
        runs.append(log)
    assert runs[0]['episodes'] == runs[1]['episodes']
    a, b = (torch.load(tmp_path / f'r{k}' / 'gpa.pt')['state_dict'] for k in range(2))
    assert all(torch.equal(a[k], b[k]) for k in a)
