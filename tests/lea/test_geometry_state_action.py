"""Pixel rays, the eq. 1-4 state, the action grid and its head velocities, and the reward."""
import math

import numpy as np
import pytest

from ptz_lea_node.action import ActionConfig, ActionSpace, ActionType, LeaAction
from ptz_lea_node.detection import Detection
from ptz_lea_node.reward import RewardConfig, lea_reward, potential
from ptz_lea_node.state import NETWORK_INPUT_DIM, Observation, StateBuilder, zoom_fraction
from ptz_lea_node.view_geometry import (HeadView, angle_between, angles_to_world, annotate_rays,
                                        bearing_to_point, ground_point, in_view, pixel_ray,
                                        project, ray_angles)

DEG = math.pi / 180


def head(pan=0.0, tilt=0.0, hfov=60 * DEG, mount_yaw=0.0, zoom=1.0):
    vfov = 2 * math.atan(math.tan(hfov / 2) * 9 / 16)
    return HeadView(pan=pan, tilt=tilt, zoom=zoom, hfov=hfov, vfov=vfov, mount_yaw=mount_yaw,
                    mount_position=(0.0, 0.0, 6.0))


def test_centre_pixel_is_the_optical_axis():
    h = head(pan=0.3, tilt=-0.1, mount_yaw=1.0)
    b, e = ray_angles(pixel_ray(h, 320, 180, 640, 360))
    assert b == pytest.approx(1.3) and e == pytest.approx(-0.1)


def test_pixel_directions_follow_rep103():
    h = head()
    b_left, _ = ray_angles(pixel_ray(h, 0, 180, 640, 360))
    assert b_left == pytest.approx(30 * DEG)          # left edge = +hfov/2 (counter-clockwise)
    _, e_top = ray_angles(pixel_ray(h, 320, 0, 640, 360))
    assert e_top == pytest.approx(h.vfov / 2)          # top edge looks up


def test_project_inverts_pixel_ray_and_ground_point():
    h = head(pan=-0.4, tilt=-0.2, hfov=20 * DEG, mount_yaw=0.7)
    for u, v in [(100, 50), (600, 300), (320, 180)]:
        b, e = ray_angles(pixel_ray(h, u, v, 640, 360))
        x, y = project(h, b, e)
        assert (x, y) == pytest.approx(((u - 320) / 640, (v - 180) / 360), abs=1e-9)
    ray = pixel_ray(h, 320, 300, 640, 360)
    g = ground_point(h, ray)
    assert g[2] == 0.0
    b, e = bearing_to_point(h, g)
    assert angle_between(b, e, *ray_angles(ray)) < 1e-9
    assert ground_point(head(tilt=0.3), pixel_ray(head(tilt=0.3), 320, 180, 640, 360)) is None
    assert in_view(h, *ray_angles(ray)) and not in_view(h, h.yaw + math.pi, 0.0)


def test_angles_to_world_clamps_to_limits():
    h = HeadView(pan=0, tilt=0, zoom=1, hfov=1, vfov=0.6, mount_yaw=0.5,
                 pan_limits=(-1.0, 1.0), tilt_limits=(-0.5, 0.5))
    assert angles_to_world(h, 0.9, 0.1) == pytest.approx((0.4, 0.1))
    assert angles_to_world(h, 3.0, -1.0) == pytest.approx((1.0, -0.5))


def test_annotate_rays_fills_world_fields():
    d = Detection('person', 0.5, cx=320, cy=300, width=10, height=20, image_width=640, image_height=360)
    (out,) = annotate_rays(head(tilt=-0.2), [d])
    assert out.bearing == pytest.approx(0.0) and out.elevation < -0.2 and out.ground is not None


def test_state_vector_eq_1_to_4():
    sb = StateBuilder()
    s0 = sb.build(Observation(True, 0.1, -0.2, 0.01, 0.5, zoom_fraction=0.0))
    assert list(s0.vector()) == pytest.approx([0.1, -0.2, 0.01, 0.5, 0, 0.0, 0, 0])
    sb.record(LeaAction(ActionType.RIGHT, 0.5))
    s1 = sb.build(Observation(True, 0.04, -0.15, 0.012, 0.6, zoom_fraction=0.2))
    assert list(s1.vector()) == pytest.approx([0.04, -0.15, 0.012, 0.6, 4, 0.5, -0.06, 0.05])
    x = s1.network_input(2.0)
    assert x.shape == (NETWORK_INPUT_DIM,) and x.dtype == np.float32
    assert x[5 + ActionType.RIGHT] == 1.0
    gone = sb.build(Observation(False, zoom_fraction=0.2))
    assert not gone.visible and gone.c_target == 0 and gone.x_trend == 0
    assert zoom_fraction(1.0, (1, 30)) == 0 and zoom_fraction(30, (1, 30)) == pytest.approx(1)


def test_action_space_and_velocities():
    sp = ActionSpace(ActionConfig(durations=(0.2, 0.5, 1.0, 2.0)))
    assert sp.n == 28
    for i in range(sp.n):
        assert sp.index(sp.action(i)) == i
    wide = 60 * DEG
    v = sp.velocity(LeaAction(ActionType.LEFT, 1.0), wide)
    assert (v.pan_fraction, v.tilt_fraction, v.zoom_fraction) == (1.0, 0.0, 0.0)
    v = sp.velocity(LeaAction(ActionType.RIGHT, 1.0), 0.05)        # tele: proportional speed
    assert v.pan_fraction == pytest.approx(-0.1)
    assert sp.velocity(LeaAction(ActionType.UP, 0.2), wide).tilt_fraction == 1.0
    assert sp.velocity(LeaAction(ActionType.ZOOM_OUT, 0.2), wide).zoom_fraction == -1.0
    h = HeadView(pan=0, tilt=0, zoom=1, hfov=wide, vfov=0.6, max_pan_rate=0.2, max_tilt_rate=0.1)
    assert sp.velocity(LeaAction(ActionType.DOWN, 0.5), wide).rates(h) == (0.0, -0.1, 0.0)
    with pytest.raises(ValueError, match='outside'):
        sp.action(28)
    with pytest.raises(ValueError, match='increasing'):
        ActionSpace(ActionConfig(durations=(1.0, 0.5)))
    with pytest.raises(ValueError, match='positive'):
        LeaAction(ActionType.UP, 0.0)


def test_reward_pays_for_confidence_centring_and_size():
    cfg = RewardConfig()
    base = Observation(True, 0.3, 0.0, 0.001, 0.5)
    better_conf = Observation(True, 0.3, 0.0, 0.001, 0.7)
    centred = Observation(True, 0.0, 0.0, 0.001, 0.5)
    bigger = Observation(True, 0.3, 0.0, 0.004, 0.5)
    r0, _ = lea_reward(base, base, 0.5, cfg)
    for o in (better_conf, centred, bigger):
        r, term = lea_reward(base, o, 0.5, cfg)
        assert r > r0 and not term
    r_done, term = lea_reward(base, Observation(True, 0, 0, 0.02, 0.92), 0.5, cfg)
    assert term and r_done > 1.0
    r_lost, term = lea_reward(base, Observation(False), 0.5, cfg)
    assert term and r_lost < -1.0
    assert potential(Observation(False), cfg) == 0.0
    # Longer actions cost more time.
    assert lea_reward(base, base, 2.0, cfg)[0] < r0
