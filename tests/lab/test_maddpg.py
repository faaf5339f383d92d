"""The flat MADDPG baseline: networks, one update, the controller, weights, play and a tiny
end-to-end training run."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from ptz_lab.flat_env import FlatEnv
from ptz_lab.maddpg import (Actors, Critics, Maddpg, MaddpgConfig, MaddpgController, ReplayBuffer,
                            load_actors, load_controller, play, save_actors)
from ptz_lab.metrics import EpisodeRecord
from ptz_lea_node.action import NUM_TYPES

CFG = MaddpgConfig()


def batch(n=64, seed=0):
    rng = np.random.default_rng(seed)
    buf = ReplayBuffer(n, CFG, rng)
    for _ in range(n):
        a = np.zeros((3, CFG.action_dim), np.float32)
        a[np.arange(3), rng.integers(0, NUM_TYPES, 3)] = 1
        a[:, -1] = rng.uniform(-1, 1, 3)
        buf.add(rng.normal(size=(3, CFG.input_dim)), a, rng.uniform(), rng.normal(size=(3, CFG.input_dim)),
                bool(rng.uniform() < 0.2))
    return buf.sample(n)


def test_config_matches_the_env():
    env = FlatEnv()
    cfg = MaddpgConfig.for_env(env, 3)
    assert cfg == CFG and cfg.obs_dim == env.obs_dim and (cfg.d_min, cfg.d_max) == (env.d_min, env.d_max)
    assert cfg.action_dim == 7 + 1 and cfg.input_dim == 35 + 8


def test_actor_and_critic_shapes_and_decentralised_actors():
    torch.manual_seed(0)
    actors, critics = Actors(CFG), Critics(CFG)
    x = torch.randn(8, 3, CFG.input_dim)
    for explore in (True, False):
        a, raw = actors.act(x, explore)
        assert a.shape == (8, 3, CFG.action_dim) and raw.shape == (8, 3, 7 + 2)
        assert torch.all(a[..., :7].sum(-1) == 1)
        assert torch.all(a[..., :7].max(-1).values == 1) and torch.all(a[..., -1].abs() <= 1)
    assert critics(x, a).shape == (8, 3)
    # Agent 0's greedy action depends on its own input only; the critics see everyone.
    x2 = x.clone()
    x2[:, 1:] = torch.randn(8, 2, CFG.input_dim)
    assert torch.equal(actors.act(x, False)[0][:, 0], actors.act(x2, False)[0][:, 0])
    assert not torch.equal(actors.act(x, False)[0][:, 1:], actors.act(x2, False)[0][:, 1:])
    assert not torch.allclose(critics(x, a)[:, 0], critics(x2, a)[:, 0])
    # Gumbel straight-through: the hard sample still carries a gradient to the logits.
    a, _ = actors.act(x, True)
    a[..., :7].pow(2).mul(torch.arange(7.0)).sum().backward()
    assert actors.net[0].weight.grad.abs().sum() > 0


def test_one_update_moves_every_network_and_fits_a_fixed_batch():
    torch.manual_seed(0)
    m = Maddpg(CFG)
    before = {k: [p.detach().clone() for p in getattr(m, k).parameters()]
              for k in ('actors', 'critics', 'target_actors', 'target_critics')}
    b = batch()
    first = m.update(*b)
    for k, ps in before.items():
        assert all(not torch.equal(p0, p) for p0, p in zip(ps, getattr(m, k).parameters())), k
    # Soft targets: theta' moved by tau of the way (here from the same start).
    for t, s, p0 in zip(m.target_critics.parameters(), m.critics.parameters(), before['critics']):
        assert torch.allclose(t, 0.99 * p0 + 0.01 * s, atol=1e-6)
    losses = [m.update(*b)['critic_loss'] for _ in range(150)]
    assert losses[-1] < 0.3 * first['critic_loss']
    assert np.isfinite(first['actor_loss'])


def test_the_actor_step_raises_its_critics_value():
    """The actor loss is -Q_i at the actor's own action: after steps on a frozen critic, the
    greedy actions score higher under it."""
    torch.manual_seed(1)
    m = Maddpg(CFG, tau=1e-9)
    x, a, r, x2, d = batch(seed=2)
    m.critic_opt.param_groups[0]['lr'] = 0.0           # critics frozen
    own = torch.eye(3).reshape(1, 3, 3, 1)

    def value():
        with torch.no_grad():
            mine, _ = m.actors.act(x, False)
            return float(m.critics(x, own * mine[:, None] + (1 - own) * a[:, None]).mean())
    v0 = value()
    for _ in range(60):
        m.update(x, a, r, x2, d)
    assert value() > v0


def test_controller_actions_fit_the_env_and_remember_the_previous_action():
    torch.manual_seed(0)
    env = FlatEnv()
    obs, _ = env.reset(seed=0, options={'scenario': 3})
    ctl = MaddpgController(Actors(CFG), explore=True)
    x, vec, act = ctl.step(obs)
    assert x.shape == (3, CFG.input_dim) and np.array_equal(x[:, :CFG.obs_dim], obs)
    assert not x[:, CFG.obs_dim:].any()                 # no previous action after reset
    assert np.array_equal(ctl.inputs(obs)[:, CFG.obs_dim:], vec)
    assert env.check_actions(act) and act.shape == (3, 2)
    assert np.array_equal(act[:, 0], vec[:, :NUM_TYPES].argmax(1))
    ctl.reset()
    assert not ctl.previous.any()
    with pytest.raises(ValueError, match='shape'):
        ctl.act(obs[:2])
    with pytest.raises(ValueError, match='finite'):
        ctl.act(np.full_like(obs, np.nan))


def test_play_is_greedy_and_deterministic():
    torch.manual_seed(0)
    env = FlatEnv()
    ctl = MaddpgController(Actors(CFG))
    a = play(ctl, env, seed=1, scenario=10)
    b = play(ctl, env, seed=1, scenario=10)
    assert isinstance(a, EpisodeRecord) and a.steps == env.steps
    assert np.array_equal(a.covered, b.covered) and np.array_equal(a.step_times, b.step_times)
    assert a.step_times[-1] == pytest.approx(60.0) or a.enhanced[-1].all()


def test_save_load_round_trip(tmp_path):
    torch.manual_seed(0)
    actors = Actors(CFG)
    path = tmp_path / 'm.pt'
    save_actors(path, actors, meta={'seed': 4})
    loaded, meta = load_actors(path)
    assert meta == {'seed': 4} and loaded.cfg == CFG
    obs = np.random.default_rng(0).normal(size=(3, CFG.obs_dim))
    assert np.array_equal(MaddpgController(actors).act(obs), load_controller(path).act(obs))


def test_load_refuses_bad_files(tmp_path):
    junk = tmp_path / 'junk.pt'
    junk.write_bytes(b'not a torch file')
    other = tmp_path / 'other.pt'
    torch.save({'something': 1}, other)
    wrong = tmp_path / 'wrong.pt'
    save_actors(wrong, Actors(CFG))
    blob = torch.load(wrong, weights_only=True)
    blob['config']['hidden'] = 32                       # state dict of another size
    torch.save(blob, wrong)
    old = tmp_path / 'v1.pt'                            # the slot formulation's actors
    save_actors(old, Actors(CFG))
    blob = torch.load(old, weights_only=True)
    blob['version'] = 1
    torch.save(blob, old)
    for path, match in ((junk, 'readable'), (other, 'not a MADDPG'), (wrong, 'size mismatch'),
                        (old, 'version 1 of the actors file.*retrain'), (tmp_path / 'missing.pt', 'readable')):
        with pytest.raises(ValueError, match=match):
            load_actors(path)


def tiny_args(out, seed=5):
    from ptz_lab.train_maddpg import Args
    return Args(seed=seed, episodes=3, batch_size=8, buffer_size=64, learning_starts=8,
                max_episode_time=6.0, eval_every=2, eval_episodes=1, out_dir=str(out))


def test_a_tiny_training_run_is_reproducible(tmp_path):
    from ptz_lab.train_maddpg import train
    a = train(tiny_args(tmp_path / 'a'))
    b = train(tiny_args(tmp_path / 'b'))
    c = train(tiny_args(tmp_path / 'c', seed=6))
    def learned(log):     # everything but the CPU clock
        return [{k: v for k, v in e.items() if k != 'cpu_s'} for e in log['episodes']]
    assert learned(a) == learned(b) and a['validation'] == b['validation']
    assert learned(a) != learned(c)
    cpu = [e['cpu_s'] for e in a['episodes']]
    assert cpu == sorted(cpu) and cpu[0] >= 0 and cpu[-1] <= a['cpu_s']
    assert a['updates'] > 0 and a['episodes'][-1]['critic_loss'] is not None
    wa, _ = load_actors(tmp_path / 'a' / 'maddpg.pt')
    wb, _ = load_actors(tmp_path / 'b' / 'maddpg.pt')
    assert all(torch.equal(p, q) for p, q in zip(wa.parameters(), wb.parameters()))
    log = json.loads((tmp_path / 'a' / 'log.json').read_text())
    assert log['command'].startswith('train_maddpg --seed 5') and log['cpu_s'] > 0
    assert {'reward', 'vera', 'sim_time', 'steps'} <= set(log['episodes'][0])
    assert all(e['sim_time'] <= 6.0 + 1e-6 for e in log['episodes'])
    assert (tmp_path / 'a' / 'curve.png').stat().st_size > 1000


def test_training_stops_with_the_episode_that_reaches_the_step_budget(tmp_path):
    import dataclasses
    from ptz_lab.train_maddpg import train
    args = dataclasses.replace(tiny_args(tmp_path), episodes=50, total_steps=12, eval_every=0)
    log = train(args)
    steps = [e['steps'] for e in log['episodes']]
    assert log['stopped_by'] == 'total_steps' and len(steps) < 50
    assert sum(steps) == log['joint_steps'] >= 12 > sum(steps[:-1])


def test_bad_training_arguments_are_refused(capsys):
    from ptz_lab.train_maddpg import main
    for argv in (['--episodes', '0'], ['--total-steps', '-1'], ['--tau', '0'], ['--suite-seed', '0'],
                 ['--batch-size', '512', '--buffer-size', '256'], ['--suite', 'scale']):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
