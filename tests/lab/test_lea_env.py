"""The training env keeps the gymnasium contract (check_env, seeded reset) and ends episodes as
the executor would: done by the success rule (3 consecutive frames at an observed 0.9), lost
when the target leaves the picture; its observations never read simulator truth."""
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ptz_lab.lea_cases import single_camera
from ptz_lab.lea_env import LeaEnv, LeaEnvConfig
from ptz_lea_node.action import ActionType, LeaAction
from ptz_sim_node.suites import generate

SCENARIOS = [single_camera(generate('base', 9, i), c) for i in range(10) for c in range(3)]


def test_check_env_and_seeding():
    env = LeaEnv(SCENARIOS)
    with warnings.catch_warnings():
        warnings.simplefilter('error')  # no checker warnings either (bounded spaces etc.)
        check_env(env, skip_render_check=True)
    a, _ = env.reset(seed=5)
    seq_a = [env.step(i % env.action_space.n)[:4] for i in range(5)]
    b, _ = env.reset(seed=5)
    seq_b = [env.step(i % env.action_space.n)[:4] for i in range(5)]
    assert np.array_equal(a, b)
    for (oa, ra, ta, tra), (ob, rb, tb, trb) in zip(seq_a, seq_b):
        assert np.array_equal(oa, ob) and ra == rb and ta == tb and tra == trb
    assert env.observation_space.contains(a)


def test_the_rule_controller_finishes_and_panning_away_loses_it():
    env = LeaEnv(SCENARIOS, LeaEnvConfig(random_start_probability=0.0))
    env.reset(seed=1)
    away = env.space.index(LeaAction(ActionType.LEFT, 2.0))
    outcomes = set()
    for seed in range(12):
        env.reset(seed=seed)
        for _ in range(env.cfg.max_steps):
            # Pan away for ever: the target must leave the view (terminal, negative reward).
            obs, r, term, trunc, info = env.step(away)
            if term or trunc:
                outcomes.add(('away', term, info['success'], r < 0))
                break
    assert ('away', True, False, True) in outcomes
    # The rule controller, fed the env's own state, enhances some targets: the success rule
    # (confirm_frames consecutive frames at >= 0.9) is reachable through this env.
    from ptz_lea_node.policy import RulePolicy
    rule = RulePolicy(env.space)
    successes = 0
    for seed in range(8):
        _, info = env.reset(seed=seed)
        rewards = []
        for _ in range(env.cfg.max_steps):
            a = rule.act(env.state, env.sim.world.head_state(env.sim.cam))
            obs, r, term, trunc, info = env.step(env.space.index(a))
            rewards.append(r)
            if term or trunc:
                break
        assert term or trunc
        if info['success']:
            successes += 1
            assert info['streak'] >= env.cfg.confirm_frames
            # The done bonus (2, less the potential a terminal state gives up: at most
            # 1 + 0.3 + 0.3, and the step's costs) is the episode's largest reward.
            c = env.cfg.reward
            floor = c.done_bonus - (c.w_confidence + c.w_center + c.w_size) - 0.1
            assert rewards[-1] > floor and rewards[-1] == max(rewards)
    assert successes >= 2


def _rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, term, trunc, _ = env.step(a)
        out.append(obs)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return out


def test_observation_never_reads_truth(monkeypatch):
    """Scrambling the simulator's truth ids in every frame's detections changes no observation:
    the env finds its target by the comparator (feature, bearing, range), as the executor does."""
    import dataclasses
    from ptz_sim_node.world import World
    env = LeaEnv(SCENARIOS[:12])
    rng = np.random.default_rng(0)
    actions = [int(a) for a in rng.integers(env.action_space.n, size=25)]
    clean = _rollout(env, 11, actions)
    original = World.detections

    def scrambled(self, cam):
        return [dataclasses.replace(d, truth_id=int(rng.integers(1000, 2000)))
                for d in original(self, cam)]

    monkeypatch.setattr(World, 'detections', scrambled)
    dirty = _rollout(LeaEnv(SCENARIOS[:12]), 11, actions)
    assert len(clean) == len(dirty)
    for a, b in zip(clean, dirty):
        assert np.array_equal(a, b)
    assert any(o[0] == 1.0 for o in clean)   # the target was seen: the test is not vacuous


def test_hybrid_actions_for_pdqn():
    env = LeaEnv(SCENARIOS[:6], LeaEnvConfig(action_mode='hybrid'))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        check_env(env, skip_render_check=True)
    env.reset(seed=2)
    u = float(env.scale.u(0.7))
    obs, r, term, trunc, info = env.step((int(ActionType.ZOOM_IN), np.array([u], np.float32)))
    assert env.observation_space.contains(obs) and np.isfinite(r)
    # d_{t-1} in the state is the continuous duration over the longest one (2 s).
    assert obs[5 + 7] == pytest.approx(0.7 / 2.0, abs=1e-6)
