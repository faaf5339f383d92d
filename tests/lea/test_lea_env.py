"""The training env keeps the gymnasium contract (check_env, seeded reset) and ends episodes as
the executor would: done at the observed 0.9, lost when the target leaves the picture."""
import warnings

import numpy as np
from gymnasium.utils.env_checker import check_env

from ptz_lea_node.action import ActionType, LeaAction
from ptz_lea_node.cases import single_camera
from ptz_lea_node.lea_env import LeaEnv, LeaEnvConfig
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


def test_zooming_in_centred_target_finishes_and_panning_away_loses_it():
    env = LeaEnv(SCENARIOS, LeaEnvConfig(random_start_probability=0.0))
    env.reset(seed=1)
    zoom = env.space.index(LeaAction(ActionType.ZOOM_IN, 0.5))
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
    successes = 0
    for seed in range(6):
        env.reset(seed=seed)
        rewards = []
        for _ in range(env.cfg.max_steps):
            obs, r, term, trunc, info = env.step(zoom)
            rewards.append(r)
            if term or trunc:
                break
        assert term or trunc
        if info['success']:
            successes += 1
            # The done bonus (2, less the potential given up) dwarfs every shaping reward.
            assert rewards[-1] > 0.5 and rewards[-1] == max(rewards)
    assert successes >= 1   # zooming in alone enhances some centred-enough targets
