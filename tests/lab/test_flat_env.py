"""The flat camera-level env of the MADDPG baseline: shapes, determinism, no truth in the
observation, head limits, bad actions, episode ends, reward and record."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ptz_lab.flat_env import FlatEnv, FlatEnvConfig
from ptz_lea_node.action import ActionType
from ptz_sim_node.scenario import CameraSpec, Scenario, TargetSpec
from ptz_sim_node.suites import generate

K = 4


def random_actions(rng, n=3, d=(0.2, 2.0)):
    return np.stack([rng.integers(0, len(ActionType), n), rng.uniform(*d, n)], axis=1)


def actions(kind: ActionType, duration: float, n: int = 3):
    return np.array([[int(kind), duration]] * n, dtype=float)


def run(env, seed, options, steps, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed, options=options)
    out = [(obs, None, None)]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(random_actions(rng))
        out.append((obs, r, info))
        if term or trunc:
            break
    return out


def close_target_scene() -> Scenario:
    """One camera looking at a person 10 m away: a wide view already scores > 0.9."""
    cam = CameraSpec('cam0', mount_yaw=math.pi / 2, tilt=math.atan2(-5.15, 10.0))
    return Scenario('close', (cam,), (TargetSpec(0, 'person', (0.0, 10.0)),), dt=0.1)


def test_reset_and_step_shapes():
    env = FlatEnv()
    obs, info = env.reset(seed=3, options={'scenario': 120})
    assert obs.shape == (3, env.obs_dim) == (3, 3 + K * 8) and obs.dtype == np.float32
    assert info['sim_time'] == 0.0 and len(info['target_ids']) == 4
    assert np.all(np.isfinite(obs)) and np.all(np.abs(obs[:, :3]) <= 1.0)
    # Present flags first, then zero padding, slots ranked by confidence.
    for c in range(3):
        slots = obs[c, 3:].reshape(K, 8)
        n = len(info['detection_truth'][f'cam{c}'])
        assert slots[:n, -1].tolist() == [1.0] * n and not slots[n:].any()
        assert list(slots[:n, 4]) == sorted(slots[:n, 4], reverse=True)
    obs, r, term, trunc, info = env.step(random_actions(np.random.default_rng(0)))
    assert obs.shape == (3, env.obs_dim) and isinstance(r, float) and 0.0 <= r <= 2.0
    assert not term and not trunc and info['step'] == 1


def test_a_joint_step_is_frames_until_the_longest_move_plus_settle():
    env = FlatEnv()
    env.reset(seed=0, options={'scenario': 5})
    w = env.world
    a = actions(ActionType.LEFT, 0.2)
    a[2, 1] = 1.3
    _, _, _, _, info = env.step(a)
    assert w.step_count == 15 and info['sim_time'] == pytest.approx(1.5)   # 1.3 + 0.2 s
    env.step(actions(ActionType.STAY, 0.25))
    assert w.step_count == 15 + 5 and w.time == pytest.approx(2.0)        # ceil(0.45 / 0.1)


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    env = FlatEnv()
    a = run(env, 7, {'scenario': 60}, 8)
    b = run(FlatEnv(), 7, {'scenario': 60}, 8)
    c = run(env, 7, {'scenario': 60, 'world_seed': 123}, 8)
    assert len(a) == len(b)
    for (o1, r1, _), (o2, r2, _) in zip(a, b):
        assert np.array_equal(o1, o2) and r1 == r2
    assert not all(np.array_equal(o1, o2) for (o1, _, _), (o2, _, _) in zip(a, c))


def test_observations_do_not_depend_on_truth_ids():
    """The same scene with its targets' ids permuted: observations and rewards are equal, only
    the truth beside them changes."""
    sc = generate('base', 0, 140)
    ids = [t.id for t in sc.targets]
    perm = {i: 100 + j for i, j in zip(ids, reversed(range(len(ids))))}
    scrambled = dataclasses.replace(
        sc, targets=tuple(dataclasses.replace(t, id=perm[t.id]) for t in sc.targets))
    a = run(FlatEnv(), 2, {'scenario': sc, 'world_seed': 9}, 12)
    b = run(FlatEnv(), 2, {'scenario': scrambled, 'world_seed': 9}, 12)
    seen = 0
    for (o1, r1, i1), (o2, r2, i2) in zip(a[1:], b[1:]):
        assert np.array_equal(o1, o2) and r1 == r2
        for cam, truth in i1['detection_truth'].items():
            assert i2['detection_truth'][cam] == tuple(perm[t] for t in truth)
            seen += len(truth)
    assert seen > 0


def test_heads_stay_inside_their_limits():
    """Every axis driven into both of its limits (at the wide zoom pan and tilt run at top
    speed): the World clamps, and the heads stop there."""
    env = FlatEnv(FlatEnvConfig(max_episode_time=400.0))
    env.reset(seed=1, options={'scenario': 0})
    lim = [env.world.head_state(c) for c in range(3)]
    reached = set()
    for kind, steps in ((ActionType.LEFT, 20), (ActionType.RIGHT, 40), (ActionType.UP, 6),
                        (ActionType.DOWN, 10), (ActionType.ZOOM_IN, 3), (ActionType.ZOOM_OUT, 3)):
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(actions(kind, 2.0))
            assert not (term or trunc)
            for c in range(3):
                h, L = env.world.head_state(c), lim[c]
                for name, v, lo, hi in (('pan', h.pan, L.pan_min, L.pan_max),
                                        ('tilt', h.tilt, L.tilt_min, L.tilt_max),
                                        ('zoom', h.zoom, L.zoom_min, L.zoom_max)):
                    assert lo - 1e-9 <= v <= hi + 1e-9, (name, v, lo, hi)
                    reached |= {f'{name}_min'} if abs(v - lo) < 1e-6 else set()
                    reached |= {f'{name}_max'} if abs(v - hi) < 1e-6 else set()
    assert reached == {'pan_min', 'pan_max', 'tilt_min', 'tilt_max', 'zoom_min', 'zoom_max'}


@pytest.mark.parametrize('bad, match', [
    (np.zeros((2, 2)), 'shape'), (np.zeros((3, 3)), 'shape'), (np.zeros(6), 'shape'),
    ([[7, 0.5]] * 3, 'action type'), ([[-1, 0.5]] * 3, 'action type'),
    ([[1.5, 0.5]] * 3, 'action type'), ([[0, 0.1]] * 3, 'duration'), ([[0, 2.5]] * 3, 'duration'),
    ([[0, math.nan]] * 3, 'finite'), ([[0, math.inf]] * 3, 'finite'),
    ([['a', 1.0]] * 3, 'numbers'),
])
def test_bad_actions_raise_value_error(bad, match):
    env = FlatEnv()
    env.reset(seed=0, options={'scenario': 0})
    t = env.world.time
    with pytest.raises(ValueError, match=match):
        env.step(bad)
    assert env.world.time == t and env.steps == 0      # nothing happened


def test_step_outside_an_episode_is_refused():
    env = FlatEnv()
    with pytest.raises(RuntimeError, match='reset'):
        env.step(actions(ActionType.STAY, 0.2))
    with pytest.raises(ValueError):
        FlatEnv(FlatEnvConfig(suite='nope'))
    with pytest.raises(ValueError, match='out of range'):
        env.reset(options={'scenario': 150})


def test_an_episode_is_truncated_at_60_s():
    env = FlatEnv()
    env.reset(seed=4, options={'scenario': 140})
    done, steps = False, 0
    while not done:
        _, _, term, trunc, info = env.step(actions(ActionType.STAY, 1.7))
        done, steps = term or trunc, steps + 1
    assert trunc and not term and info['sim_time'] == pytest.approx(60.0)
    assert steps == math.ceil(60 / 1.9)          # the last step is cut at 60 s
    rec = env.record()
    assert rec.steps == steps and rec.step_times[-1] == pytest.approx(60.0)
    with pytest.raises(RuntimeError, match='over'):
        env.step(actions(ActionType.STAY, 0.2))


def test_an_episode_terminates_when_every_target_is_enhanced():
    env = FlatEnv(FlatEnvConfig(scenarios=(close_target_scene(),)))
    env.reset(seed=0, options={'scenario': 0})
    _, r, term, trunc, info = env.step(actions(ActionType.STAY, 0.2, n=1))
    assert term and not trunc and info['vera'] == 1.0 and info['enhanced'] == (True,)
    # Coverage 1, the centred target at > 0.9, and its confirmation paid (enhance_weight 1).
    assert info['camera_confidence']['cam0'] > 0.9 and info['newly_enhanced'] == 1
    assert info['looked_at'] == (0,)
    assert r == pytest.approx(0.5 + 0.5 * info['camera_confidence']['cam0'] + 1.0)
    rec = env.record()
    assert rec.steps == 1 and rec.enhanced[-1].all() and rec.covered[-1].all()


def test_reward_pays_coverage_what_each_camera_centres_and_confirmations():
    """C_i is the score of camera i's detection nearest its image centre (what it looks at, not
    a chosen slot); a step that confirms targets pays enhance_weight per share of them."""
    for weight in (1.0, 0.0):
        env = FlatEnv(FlatEnvConfig(enhance_weight=weight))
        env.reset(seed=5, options={'scenario': 130})
        _, r, _, _, info = env.step(actions(ActionType.STAY, 0.5))
        w = env.world
        seen = w.observed_confidence()
        cov = (seen > 0).any(axis=0).mean()
        confs = []
        for c in range(3):
            dets = w.detections_with_rays(c)
            centred = min(dets, key=lambda d: math.hypot(d.x_offset, d.y_offset)) if dets else None
            confs.append(0.0 if centred is None else centred.confidence)
            assert info['looked_at'][c] == (None if centred is None else centred.truth_id)
        assert sum(c > 0 for c in confs) >= 1              # the test scores a real detection
        newly = info['newly_enhanced']
        assert r == pytest.approx(0.5 * cov + 0.5 * np.mean(confs) + weight * newly / w.num_targets)
        assert info['coverage'] == pytest.approx(cov)
    with pytest.raises(ValueError, match='enhance_weight'):
        FlatEnv(FlatEnvConfig(enhance_weight=-1.0))


def test_record_matches_the_steps():
    env = FlatEnv()
    steps = run(env, 11, {'scenario': 75}, 6)
    rec = env.record()
    assert rec.steps == len(steps) - 1
    assert np.allclose(rec.step_times, [i['sim_time'] for _, _, i in steps[1:]])
    assert np.allclose(rec.covered.mean(axis=1), [i['coverage'] for _, _, i in steps[1:]])
    assert rec.enhanced[-1].tolist() == list(steps[-1][2]['enhanced'])
