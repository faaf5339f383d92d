"""Motion and optics as cameras meet them: finite head acceleration, defocus after a zoom, and
frames taken while the head still moves (what the envs observe after settle_time)."""
import math

import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_lab.sim_env import SingleCameraEnv
from ptz_sim_node.scenario import ScenarioError, load_scenario, scenario_to_dict
from ptz_sim_node.world import World
from simtools import one_camera, person


def test_head_accelerates_at_the_cameras_rate():
    s = one_camera([person(0, 100.0, 0.0)])
    a = s.cameras[0].max_pan_accel
    assert a == pytest.approx(math.radians(30.0))
    w = World(s, seed=0)
    w.command(0, HeadCommand.velocity(pan_rate=math.radians(10), duration=3.0))
    w.advance(0.1)
    st = w.head_state(0)
    assert st.pan_rate == pytest.approx(a * 0.1) and st.pan == pytest.approx(0.5 * a * 0.01)


def test_env_frame_is_taken_while_the_head_still_brakes_and_shows_blur():
    env = SingleCameraEnv([one_camera([person(0, 120.0, 0.0)], tilt=-0.045)], focus='any')
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0, 0.0, 1.0], np.float32))        # full pan speed for 1 s
    st = env.world.head_state(0)
    # 10 deg/s braking at 30 deg/s^2 takes 1/3 s: 0.2 s after the deadline it still turns.
    assert st.moving and st.pan_rate == pytest.approx(math.radians(10) - math.radians(30) * 0.2)
    assert env.world.view().blur_px[0, 0] > 0
    env.step(np.array([0.0, 0.0, 0.0, 1.0], np.float32))
    assert not env.world.head_state(0).moving and env.world.view().blur_px[0, 0] == 0


def test_a_zoom_change_defocuses_for_the_focus_time():
    s = one_camera([person(0, 100.0, 0.0)], tilt=-0.0515, focus_time=0.5)
    w = World(s, seed=0)
    w.command(0, HeadCommand.velocity(zoom_rate=1.0, duration=1.0))
    w.advance(1.3)                       # the zoom motor has stopped (0.2 s braking), 0.1 s ago
    soft = w.expected_confidence(0)[0]
    assert w.head.still[0, 2] == pytest.approx(0.1)
    w.advance(0.2)
    softer_less = w.expected_confidence(0)[0]
    w.advance(0.3)                       # 0.6 s after the zoom stopped: sharp again
    sharp = w.expected_confidence(0)[0]
    assert soft < softer_less < sharp and w.view().blur_px[0, 0] == 0
    ideal = World(one_camera([person(0, 100.0, 0.0)], tilt=-0.0515, focus_time=0.0), seed=0)
    ideal.command(0, HeadCommand.velocity(zoom_rate=1.0, duration=1.0))
    ideal.advance(1.3)
    assert ideal.expected_confidence(0)[0] == pytest.approx(sharp)


def test_camera_dynamics_fields_load_and_validate():
    d = scenario_to_dict(one_camera([person()]))
    d['cameras'][0].update(max_pan_accel=float('inf'), focus_time=0.8, max_zoom_accel=2.0)
    c = load_scenario(d).cameras[0]
    assert c.max_pan_accel == math.inf and c.focus_time == 0.8 and c.max_zoom_accel == 2.0
    d['cameras'][0]['max_tilt_accel'] = 0.0
    with pytest.raises(ScenarioError, match=r'^cameras\[0\]\.max_tilt_accel: must be > 0'):
        load_scenario(d)
    d['cameras'][0]['max_tilt_accel'] = 1.0
    d['cameras'][0]['focus_time'] = -1.0
    with pytest.raises(ScenarioError, match=r'^cameras\[0\]\.focus_time: must be >= 0'):
        load_scenario(d)
