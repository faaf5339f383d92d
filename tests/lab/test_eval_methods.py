"""The evaluation's non-learned methods and episode rules: the option env's evaluation
termination, the truth-informed oracle, the standalone lea_only loop and the recorder."""
import dataclasses
import math

import numpy as np
import pytest

from ptz_gpa_node.model import NO_TARGET
from ptz_lab.baselines import make_planner
from ptz_lab.ceiling import scenario_ceiling
from ptz_lab.episode import play
from ptz_lab.lea_only import LeaOnlyRunner
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lab.oracle import OraclePlanner, reachable_pairs
from ptz_sim_node.suites import generate


@pytest.fixture(scope='module')
def env():
    return OptionEnv(OptionEnvConfig(end_when='all_enhanced', max_episode_time=30.0, features=False))


def test_evaluation_episodes_end_when_every_target_is_enhanced(env):
    s = generate('base', 0, 3)
    steps = play(make_planner('hungarian'), env, seed=0, options={'scenario': s, 'world_seed': 3})
    info = steps[-1][2]
    rec = env.record()
    assert rec.steps == len(steps)
    # Hungarian enhances every target of this scene, and the episode stops at the first step
    # whose end has every target enhanced, not later.
    assert all(info['enhanced']) and info['step'] < env.cfg.max_steps
    assert not rec.enhanced[:-1].all(axis=1).any() and rec.enhanced[-1].all()
    assert rec.step_times[-1] == pytest.approx(info['sim_time'])


def test_static_episodes_are_truncated_by_steps_and_the_time_budget_cuts_steps():
    e = OptionEnv(OptionEnvConfig(end_when='all_enhanced', max_episode_time=3.0, features=False))
    s = generate('base', 0, 120)
    steps = play(make_planner('hungarian'), e, seed=0, options={'scenario': s, 'world_seed': 0})
    assert steps[-1][2]['sim_time'] <= 3.0 + 1e-6      # enhanced or not, 3 s is the end
    # Static: nobody works, so each step lets idle_step_time (1 s) pass; the 3 s budget ends
    # the episode after 3 steps, and a 2-step limit after 2.
    steps = play(make_planner('static'), e, seed=0, options={'scenario': s, 'world_seed': 0})
    assert len(steps) == 3 and steps[-1][2]['sim_time'] == pytest.approx(3.0)
    assert e.record().enhanced_count() == 0
    two = OptionEnv(OptionEnvConfig(end_when='all_enhanced', max_steps=2, max_episode_time=30.0,
                                    features=False))
    steps = play(make_planner('static'), two, seed=0, options={'scenario': s, 'world_seed': 0})
    assert len(steps) == 2 and steps[-1][2]['sim_time'] == pytest.approx(2.0)
    with pytest.raises(ValueError, match='end_when'):
        OptionEnvConfig(end_when='never').validate()
    with pytest.raises(ValueError, match='max_episode_time'):
        OptionEnvConfig(max_episode_time=0).validate()


def test_reachable_pairs_are_the_per_camera_ceiling():
    s = generate('complex', 0, 70)
    reach = reachable_pairs(s)
    assert reach.shape == (len(s.cameras), len(s.targets))
    np.testing.assert_array_equal(reach.any(axis=0), scenario_ceiling(s) >= 0.9)
    # a camera alone can never do better than the best camera
    assert not (reach & ~(scenario_ceiling(s) >= 0.9)[None]).any()


def test_oracle_sends_free_cameras_to_distinct_reachable_targets_still_to_do(env):
    s = generate('base', 0, 140)          # 4 targets, 3 cameras
    oracle = OraclePlanner(env)
    obs, _ = env.reset(seed=0, options={'scenario': s, 'world_seed': 1})
    oracle.reset()
    oracle.observe(obs)
    d = oracle.decide(None, 1)
    chosen = [a.target_id for a in d.assignments.assignments if a.target_id != NO_TARGET]
    assert len(chosen) == len(set(chosen)) == 3
    reach = reachable_pairs(s)
    for c, cam in enumerate(obs.cameras):
        row = d.assignments.for_camera(cam.camera_id)[0]
        assert reach[c, env.world.target_ids.index(row.target_id)]
    # an episode: the oracle finishes this scene within the budget
    play(oracle, env, seed=0, options={'scenario': s, 'world_seed': 1})
    assert env.record().enhanced_count() == 4


def test_lea_only_enhances_by_itself_and_is_deterministic():
    r = LeaOnlyRunner(features=False, max_episode_time=30.0)
    s = generate('base', 0, 10)
    a, b = r.play(s, world_seed=5), r.play(s, world_seed=5)
    np.testing.assert_array_equal(a.enhanced, b.enhanced)
    np.testing.assert_array_equal(a.step_times, b.step_times)
    assert a.enhanced_count() >= 1 and a.duration() <= 30.0 + 1e-6
    # without any policy moves (a still head) it would enhance nothing: the LEAs do the work
    still = LeaOnlyRunner(lea=dataclasses.replace(r.lea, policy='noop'), features=False,
                          max_episode_time=10.0).play(s, world_seed=5)
    assert still.enhanced_count() == 0
    with pytest.raises(ValueError, match='max_episode_time'):
        LeaOnlyRunner(max_episode_time=0)


def test_oracle_takes_the_still_target_before_a_fast_one(env):
    """MOTION_COST_S: of two targets side by side that one camera can enhance, the oracle
    sends it to the still one first, whichever of the two is the mover, although the mover
    comes straight at the camera (nearer, so cheaper to slew and zoom to by the other terms)."""
    s = generate('base', 0, 140)
    reach = reachable_pairs(s)
    c, j = map(int, np.argwhere(reach)[0])
    cam, t = s.cameras[c], s.targets[j]
    x, y = t.position
    home = math.atan2(cam.position[1] - y, cam.position[0] - x)      # towards the camera
    side = (-math.sin(home), math.cos(home))
    for mover in (0, 1):
        pair = []
        for k in (0, 1):
            px, py = x + 3.0 * k * side[0], y + 3.0 * k * side[1]
            moving = k == mover
            pair.append(dataclasses.replace(
                t, id=k, position=(px, py), heading=home if moving else t.heading,
                speed=8.0 if moving else 0.0,
                waypoints=((px + 20.0 * math.cos(home), py + 20.0 * math.sin(home), 0.0),) if moving else ()))
        scene = dataclasses.replace(s, cameras=(cam,), targets=tuple(pair))
        assert reachable_pairs(scene).all()
        oracle = OraclePlanner(env)
        obs, _ = env.reset(seed=0, options={'scenario': scene, 'world_seed': 1})
        oracle.reset()
        oracle.observe(obs)
        d = oracle.decide(None, 1)
        assert d.assignments.assignments[0].target_id == 1 - mover
