"""train_gpa_finetune: explored decisions are feasible joint choices, an untrained start is
Hungarian, and a tiny run end to end writes a loadable planner that starts from iteration -1."""
from __future__ import annotations

import json

import numpy as np
import pytest

from ptz_gpa_node.assignments import locked
from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.pair_net import PairNet
from ptz_gpa_node.planner import load_planner
from ptz_lab.baselines import make_planner
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lab.train_gpa_finetune import Args, explored_choice, main, parse_ranges, start_network
from ptz_sim_node.suites import generate


def test_explored_choices_are_joint_and_tiny_noise_is_the_greedy_decision():
    env = OptionEnv(OptionEnvConfig(features=False, end_when='all_enhanced', max_steps=5))
    planner = start_network(Args(init=''))
    hungarian = make_planner('hungarian')
    rng = np.random.default_rng(0)
    checked = differed = same = 0
    for k in range(3):
        obs, _ = env.reset(seed=k, options={'scenario': generate('complex', 100, 70 + k),
                                            'world_seed': k})
        planner.reset()
        done, step = False, 0
        while not done:
            step += 1
            g = planner.observe(obs)
            mask = g.mask_matrix().numpy()
            free = ~np.array(locked(planner._inp), dtype=bool)
            d = planner.decide(g, step)
            greedy = d.choice.numpy()
            assert np.array_equal(explored_choice(planner, g, 1e-6, rng), greedy)
            # Untrained, the residual network is the Hungarian baseline (pair_net's prior),
            # except that it stays rather than doubling up on a target already enhanced.
            if not any(t.enhanced for t in planner._targets):
                hungarian._inp, hungarian._targets = planner._inp, planner._targets
                assert np.array_equal(hungarian.decide(g, step).choice.numpy(), greedy)
                same += 1
            noisy = explored_choice(planner, g, 5.0, rng)
            assert (noisy[~free] == NO_TARGET).all()
            assert all(mask[c, t] for c, t in enumerate(noisy.tolist()) if t != NO_TARGET)
            differed += int(not np.array_equal(noisy, greedy))
            checked += int(free.any() and mask.any())
            obs, _, term, trunc, _ = env.step(d.assignments)
            done = term or trunc
    assert checked >= 6 and differed >= 1 and same >= 3


def test_tiny_run_writes_a_loadable_pair_planner_and_refuses_bad_arguments(tmp_path, capsys):
    out = tmp_path / 'run'
    assert main(['--init', '', '--iterations', '1', '--scenes-per-iter', '2', '--samples', '2',
                 '--noise', '3.0', '--min-gain', '0', '--suites', 'base:1', '--val-suites', 'base:0-1',
                 '--max-steps', '6', '--jobs', '1', '--threads', '1', '--out-dir', str(out)]) == 0
    log = json.loads((out / 'log.json').read_text())
    assert [r['iteration'] for r in log['iterations']] == [-1, 0]
    assert log['iterations'][0]['validation_vera'] == log['hungarian_validation_vera']   # = Hungarian
    assert 'train_gpa_finetune' in log['command'] and (out / 'curve.png').stat().st_size > 0
    planner = load_planner(out / 'pair.pt')
    assert isinstance(planner.net, PairNet) and planner.net.cfg.prior
    for bad, text in ((['--init', 'nothere.pt'], 'init: no weights file'),
                      (['--val-suites', 'complex:90-120'], 'val_suites'),
                      (['--noise', '0'], 'noise')):
        with pytest.raises(SystemExit) as exc:
            main([*bad, '--out-dir', str(out)])
        assert exc.value.code == 2 and text in capsys.readouterr().err


def test_validation_ranges_parse_and_refuse():
    assert parse_ranges('complex:34-36,dispatch:2') == [('complex', 34), ('complex', 35),
                                                        ('complex', 36), ('dispatch', 2)]
    for bad in ('complex:5-2', 'nosuch:0-1', 'base:x'):
        with pytest.raises(ValueError):
            parse_ranges(bad)
