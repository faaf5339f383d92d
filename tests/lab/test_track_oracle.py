"""TrackOracle: the oracle's choice among the planner's own tracks (DAgger's labels), and the
imitation trainer end to end on a tiny budget."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.planner import load_planner
from ptz_gpa_node.pair_net import PairNet
from ptz_lab.baselines import make_planner
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lab.track_oracle import TrackOracle
from ptz_sim_node.suites import generate


def test_labels_are_feasible_tracks_matched_to_their_true_targets():
    env = OptionEnv(OptionEnvConfig(suite='complex', features=False, end_when='all_enhanced',
                                    max_steps=6))
    planner, oracle = make_planner('hungarian'), TrackOracle(env)
    labelled = stays = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed, options={'scenario': generate('complex', 100, seed)})
        planner.reset()
        oracle.reset()
        done, step = False, 0
        while not done:
            step += 1
            g = planner.observe(obs)
            inp, targets = planner._inp, planner._targets
            w = env.world
            j_of = oracle.match(inp, targets)
            for t, j in zip(targets, j_of):
                if j >= 0 and t.position_known:   # matched to the nearest true target, within 15 m
                    d = np.hypot(*(w.xy - np.array(t.position)).T)
                    assert j == int(np.argmin(d)) and d[j] <= 15.0
            mask = g.mask_matrix().numpy()
            label = oracle.choose(inp, targets, mask)
            for c, (cam, k) in enumerate(zip(inp.cameras, label.tolist())):
                if cam.lea.busy and cam.lea.target_id >= 0:
                    assert k == NO_TARGET                   # locked cameras are not labelled
                elif k == NO_TARGET:
                    stays += 1
                else:
                    assert mask[c, k] and j_of[k] >= 0      # a feasible, matched track
                    labelled += 1
            obs, _, term, trunc, _ = env.step(planner.decide(g, step).assignments)
            done = term or trunc
    assert labelled > 5


def test_oracle_labels_on_tracks_beat_hungarian_on_dispatch():
    """Executing the labels: what imitation aims at. Dispatch scenes of training seed 100."""
    from ptz_lab.baselines import _TrackedPlanner

    env = OptionEnv(OptionEnvConfig(features=False, end_when='all_enhanced', max_steps=100,
                                    max_episode_time=30.0))

    class Labelled(_TrackedPlanner):
        def __init__(self):
            super().__init__()
            self.oracle = TrackOracle(env)

        def reset(self):
            super().reset()
            self.oracle.reset()

        def _choose(self, inp, targets, mask, free):
            return self.oracle.choose(inp, targets, mask)

    scenes = [generate('dispatch', 100, i) for i in range(3)]
    vera = {}
    for name, planner in (('labels', Labelled()), ('hungarian', make_planner('hungarian'))):
        done = total = 0
        for i, s in enumerate(scenes):
            from ptz_lab.episode import play
            play(planner, env, seed=i, options={'scenario': s, 'world_seed': i})
            rec = env.record()
            done, total = done + rec.enhanced_count(), total + rec.num_targets
        vera[name] = done / total
    assert vera['labels'] > vera['hungarian'], vera


@pytest.mark.slow
def test_train_gpa_imitation_tiny_run_writes_a_loadable_pair_planner(tmp_path):
    from ptz_lab.train_gpa_imitation import main

    out = tmp_path / 'run'
    assert main(['--rounds', '2', '--episodes-per-round', '3', '--val-episodes', '1',
                 '--epochs', '2', '--suites', 'base:1,complex:1', '--jobs', '1', '--threads', '1',
                 '--max-steps', '8', '--prior', 'true', '--out-dir', str(out)]) == 0
    log = json.loads((out / 'log.json').read_text())
    assert [r['round'] for r in log['rounds']] == [0, 1]
    assert log['rounds'][0]['beta'] == 1.0 and log['rounds'][1]['beta'] == 0.5
    assert log['rounds'][1]['decisions'] > log['rounds'][0]['decisions'] > 0
    assert set(log['hungarian_validation_vera']) == {'base', 'complex'}
    assert (out / 'curve.png').stat().st_size > 0 and 'train_gpa_imitation' in log['command']
    planner = load_planner(out / 'pair.pt')
    assert isinstance(planner.net, PairNet) and planner.net.cfg.prior    # the residual variant
    with pytest.raises(SystemExit):                   # a misspelt boolean is refused, not False
        main(['--prior', 'ture', '--out-dir', str(out)])


def test_imitation_loss_learns_fixed_labels():
    """Fitting a few labelled graphs drives the cross-entropy down: the loss can be learnt."""
    from gpa.scenes import random_scene
    from ptz_gpa_node.graph import build_graph
    from ptz_gpa_node.planner import PlannerConfig, make_net
    from ptz_lab.train_gpa_imitation import imitation_loss

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    samples = []
    for k in range(6):
        g = build_graph(*random_scene(3, 4, seed=k))
        mask = g.mask_matrix().numpy()
        label = np.array([int(rng.choice(np.flatnonzero(m))) if m.any() and rng.random() < 0.8
                          else NO_TARGET for m in mask])
        samples.append((g, torch.from_numpy(label), torch.ones(3, dtype=torch.bool)))
    net = make_net('pair', PlannerConfig(), {'pair_hidden': 32})
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    first = float(imitation_loss(net, samples))
    for _ in range(150):
        loss = imitation_loss(net, samples)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss) < 0.3 * first
