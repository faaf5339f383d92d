"""Gymnasium envs: the checker passes, focus options work, termination/truncation, reward_fn."""
import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ptz_common.command import HeadCommand
from ptz_lab.sim_env import OBS_INDEX, MultiCameraEnv, SingleCameraEnv
from ptz_sim_node.suites import generate
from sim.simtools import one_camera, person


@pytest.mark.filterwarnings('ignore::UserWarning')
def test_gymnasium_env_checker():
    check_env(SingleCameraEnv('base'), skip_render_check=True)
    check_env(SingleCameraEnv('complex', render_mode='rgb_array', render_size=(160, 90)))
    check_env(MultiCameraEnv('base'), skip_render_check=True)


def test_default_focus_is_in_view_and_below_done():
    env = SingleCameraEnv('base')
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        assert obs[OBS_INDEX['visible']] in (0.0, 1.0)
        assert 0 < info['expected_confidence'] < 0.9
        assert env.observation_space.contains(obs)


def test_out_of_view_focus_carries_its_bearing():
    env = SingleCameraEnv('base', focus='out_of_view')
    obs, info = env.reset(seed=1)
    assert obs[OBS_INDEX['visible']] == 0.0 and info['expected_confidence'] == 0.0
    w, c = env.world, env.cam
    axis = w.cam.mount_yaw[c] + w.head_state(c).pan
    assert obs[OBS_INDEX['bearing_error']] * math.pi == pytest.approx(
        math.remainder(info['focus_bearing'] - axis, 2 * math.pi), abs=1e-5)


def test_specific_focus_and_camera():
    s = generate('base', 0, 140)
    env = SingleCameraEnv([s])
    obs, info = env.reset(seed=0, options={'camera': 'cam1', 'focus_id': s.targets[2].id, 'focus': 'any'})
    assert info['camera_id'] == 'cam1' and info['focus_id'] == s.targets[2].id
    with pytest.raises(ValueError, match='focus_id: 99'):
        env.reset(seed=0, options={'focus_id': 99})


def test_action_is_a_velocity_command_with_duration():
    env = SingleCameraEnv([one_camera([person(0, 120.0, 5.0)])], duration_range=(0.2, 2.0))
    env.reset(seed=0)
    pan0 = env.world.head_state(0).pan
    env.step(np.array([0.5, 0.0, 0.0, 1.5], np.float32))
    st = env.world.head_state(0)
    # Finite acceleration: ramp-up loss = braking overrun, so rate x duration once stopped; the
    # frame is taken settle_time (0.2 s) after the deadline, when 5 deg/s has braked at 30 deg/s^2.
    assert st.pan == pytest.approx(pan0 + 0.5 * math.radians(10) * 1.5, abs=1e-6)
    assert env.world.time == pytest.approx(1.5 + env.settle_time) and not st.moving
    env.step(np.array([0.0, 0.0, 0.0, 9.0], np.float32))         # duration clipped to d_max
    assert env.world.time == pytest.approx(1.7 + 2.2)
    with pytest.raises(ValueError, match='action: must be 4 finite numbers'):
        env.step(np.array([np.nan, 0, 0, 1.0]))


def test_success_terminates_and_budget_truncates():
    calls = []

    def reward(prev, info, action):
        calls.append((prev['confidence'], info['confidence']))
        return 42.0
    env = SingleCameraEnv([one_camera([person(0, 100.0, 0.0, difficulty=0.0)], tilt=-0.05)],
                          reward_fn=reward, max_steps=5, terminate_on='expected')
    env.reset(seed=0)
    # A rule that centres and zooms reaches the done threshold.
    w = env.world
    pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
    w.command(0, HeadCommand.absolute(pan, tilt, 1.0))
    w.advance(5.0)
    _, r, term, trunc, info = env.step(np.array([0, 0, 1.0, 1.5], np.float32))
    # Zoomed in, but the frame 0.2 s later is still out of focus (focus_time 0.5 s).
    assert r == 42.0 and calls and info['expected_confidence'] < 0.9 and info['streak'] == 0
    # The one success rule on the world's frame clock (10 Hz): a STAY of 0.5 s + 0.2 s settle
    # spans 7 frames; focus comes back 0.5 s after the zoom stopped, so the step ends on a streak
    # of sharp frames >= 3 (confirm_frames) and terminates.
    _, r, term, trunc, info = env.step(np.array([0, 0, 0, 0.5], np.float32))
    assert info['expected_confidence'] >= 0.9
    assert 3 <= info['streak'] <= 7 and term and info['success'] and not trunc
    env.reset(seed=0)
    for k in range(env.max_steps):
        _, _, term, trunc, _ = env.step(np.array([0, 0, -1.0, 0.2], np.float32))
    assert not term and trunc


def test_multi_camera_env_commands_and_metrics():
    env = MultiCameraEnv('base', max_steps=2)
    obs, info = env.reset(seed=0, options={'scenario': 120})
    assert obs['confidence'].shape == (3, 4) and 'target_mask' not in obs   # no truth count
    assert info['metrics'].num_targets == 4
    # Slots hold each camera's detections left to right, with their rays.
    for c, dets in enumerate(info['detections']):
        assert obs['detected'][c].sum() == min(len(dets), 4)
        assert [d.cx for d in dets] == sorted(d.cx for d in dets) and all(d.has_ray for d in dets)
        for k, d in enumerate(dets[:4]):
            assert obs['confidence'][c, k] == pytest.approx(d.confidence)
            assert obs['bearing'][c, k] == pytest.approx(d.bearing / math.pi, abs=1e-6)
    obs, r, term, trunc, info = env.step([HeadCommand.velocity(pan_rate=0.1, duration=1.0), None, None])
    pan0, accel = generate('base', 0, 120).cameras[0].pan, generate('base', 0, 120).cameras[0].max_pan_accel
    # At the deadline the head starts braking: the ramp-up loss is still to be made up.
    assert env.world.head_state(0).pan == pytest.approx(pan0 + 0.1 - 0.1 ** 2 / (2 * accel))
    assert 0 <= r <= 1 and len(info['detections']) == 3
    _, _, _, trunc, _ = env.step(np.tile(np.array([0, 0, 0, 0.5], np.float32), (3, 1)))
    assert trunc and env.world.head_state(0).pan == pytest.approx(pan0 + 0.1)
    with pytest.raises(ValueError, match='same camera count'):
        MultiCameraEnv([generate('base', 0, 0), generate('scale', 0, 0)])


def test_single_env_observation_uses_no_truth(monkeypatch):
    """The observation is the same when the detections carry no truth id at all: the env finds
    its target by class and bearing, as the executor does."""
    import ptz_lab.sim_env as env_mod

    def trace():
        env = SingleCameraEnv('complex')
        obs, info = env.reset(seed=5)
        out = [obs.tolist()]
        for k in range(6):
            obs, *_ = env.step(np.array([0.3 * (-1) ** k, 0.0, 0.4, 0.8], np.float32))
            out.append(obs.tolist())
        return out, info
    plain, info = trace()
    assert all(d.has_ray for d in info['detections'])
    strip = env_mod.World.detections_with_rays
    monkeypatch.setattr(env_mod.World, 'detections_with_rays',
                        lambda self, c, size=None: [d.with_(truth_id=-1) for d in strip(self, c, size)])
    assert trace()[0] == plain


def test_single_env_follows_its_target_by_bearing():
    env = SingleCameraEnv([one_camera([person(0, 120.0, 5.0)])], focus='any')
    obs, info = env.reset(seed=0)
    assert info['focus_detection'] is not None and info['focus_detection'].truth_id == 0
    assert info['estimated_bearing'] == pytest.approx(info['focus_detection'].bearing)
    assert info['truth_focus_detection'].truth_id == 0


def test_detections_with_rays_are_what_sim_node_publishes():
    from ptz_common.detection import annotate_rays
    from ptz_sim_node.world import World
    w = World(generate('complex', 0, 80), seed=0)
    w.advance(1.0)
    for c in range(3):
        for size in (None, (1920, 1080)):
            ref = annotate_rays(w.head_state(c), [d.to_detection(size) for d in w.detections(c)])
            got = w.detections_with_rays(c, size)
            assert len(got) == len(ref)
            for a, b in zip(got, ref):
                assert (a.bearing, a.elevation) == pytest.approx((b.bearing, b.elevation), abs=1e-9)
                assert (a.ground is None) == (b.ground is None)
                if a.ground is not None:
                    assert a.ground == pytest.approx(b.ground, abs=1e-6)
                assert (a.cx, a.confidence, a.truth_id) == (b.cx, b.confidence, b.truth_id)
