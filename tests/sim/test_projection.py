"""Pinhole projection: a target at a known bearing lands at the known pixel; rays invert it."""
import math

import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_sim_node.world import World
from simtools import DEG, one_camera, person

W, H = 1920, 1080
F_WIDE = (W / 2) / math.tan(30 * DEG)    # default hfov_wide = 60 deg


def world(**cam):
    return World(one_camera([person(0, 100.0, 0.0)], image_size=(W, H), **cam), seed=0)


@pytest.mark.parametrize('bearing_deg', [-20.0, -5.0, 0.0, 7.5, 25.0])
def test_point_at_known_bearing_lands_at_known_pixel(bearing_deg):
    w = world()
    b = bearing_deg * DEG
    # A point at the camera's height: on the horizon row; pan + is to the left (u decreases).
    u, v, front = w.project(0, [100 * math.cos(b), 100 * math.sin(b), 6.0])
    assert front
    assert u == pytest.approx(W / 2 - F_WIDE * math.tan(b), abs=1e-6)
    assert v == pytest.approx(H / 2, abs=1e-6)


def test_point_below_horizon_and_tilt():
    w = world()
    u, v, _ = w.project(0, [100.0, 0.0, 0.0])
    assert u == pytest.approx(W / 2)
    assert v == pytest.approx(H / 2 + F_WIDE * 6.0 / 100.0)
    # Tilting down by the depression angle puts the ground point on the optical axis.
    w2 = world(tilt=-math.atan2(6.0, 100.0))
    u, v, _ = w2.project(0, [100.0, 0.0, 0.0])
    assert (u, v) == (pytest.approx(W / 2), pytest.approx(H / 2))


def test_mount_yaw_and_pan_compose():
    w = world(mount_yaw=90 * DEG, pan=-30 * DEG)      # optical axis at world yaw 60 deg
    p = [100 * math.cos(60 * DEG), 100 * math.sin(60 * DEG), 6.0]
    u, v, _ = w.project(0, p)
    assert (u, v) == (pytest.approx(W / 2), pytest.approx(H / 2))
    assert w.pan_tilt_towards(0, p) == (pytest.approx(-30 * DEG), pytest.approx(0.0, abs=1e-12))


def test_zoom_scales_focal_length_and_fov_limits():
    w = world(zoom=10.0)
    u, _, _ = w.project(0, [100.0, 1.0, 6.0])
    assert u == pytest.approx(W / 2 - 10 * F_WIDE * 0.01)
    st = w.head_state(0)
    assert st.hfov == pytest.approx(2 * math.atan(math.tan(30 * DEG) / 10))
    assert st.vfov == pytest.approx(2 * math.atan(math.tan(30 * DEG) / 10 * H / W))
    w30 = world(zoom=30.0)
    assert w30.head_state(0).hfov == pytest.approx(w30.scenario.cameras[0].hfov_tele)
    assert math.degrees(w30.head_state(0).hfov) == pytest.approx(2.2, abs=0.1)


def test_target_box_matches_projection_of_its_corners():
    w = world()
    v = w.view()
    t = w.scenario.targets[0]
    l, wd, h = t.size
    # The camera is above the person: the far top corners give the box top, the near bottom
    # corners its bottom.
    top = H / 2 + F_WIDE * (6.0 - h) / (100 + l / 2)
    bottom = H / 2 + F_WIDE * 6.0 / (100 - l / 2)
    assert v.v0[0, 0] == pytest.approx(top) and v.v1[0, 0] == pytest.approx(bottom)
    assert v.u0[0, 0] == pytest.approx(W / 2 - F_WIDE * (wd / 2) / (100 - l / 2))
    d = w.detections(0)[0]
    assert d.cx == pytest.approx(W / 2, abs=3) and d.cy == pytest.approx((top + bottom) / 2, abs=3)


def test_pixel_ray_inverts_projection():
    w = world(mount_yaw=0.3, pan=0.2, tilt=-0.05, zoom=3.0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = np.array([rng.uniform(50, 200), rng.uniform(-30, 30) + 40, 0.0])
        u, v, front = w.project(0, p)
        if not front:
            continue
        bearing, elev, ground, hits = w.pixel_ray(0, u, v)
        assert hits
        np.testing.assert_allclose(ground, p, atol=1e-6)
        b2, e2 = w.bearing_to(0, p)
        assert bearing == pytest.approx(b2) and elev == pytest.approx(e2)


def test_pixel_ray_above_horizon_has_no_ground_point():
    w = world()
    _, elev, ground, hits = w.pixel_ray(0, W / 2, 10.0)
    assert not hits and elev > 0 and np.all(np.isnan(ground[:2]))


def test_image_size_scales_pixels():
    w = World(one_camera([person()], image_size=(640, 360)), seed=0)
    u, v, _ = w.project(0, [100.0, 10.0, 0.0])
    u_full, v_full, _ = w.project(0, [100.0, 10.0, 0.0], image_size=(1920, 1080))
    assert (u, v) == (pytest.approx(u_full / 3), pytest.approx(v_full / 3))
    d = w.detections(0)[0]
    assert d.image_width == 640 and d.image_height == 360


def test_behind_camera_is_not_in_view_until_the_head_turns():
    w = World(one_camera([person(0, -100.0, 0.0)]), seed=0)
    assert not w.view().in_view[0, 0] and w.detections(0) == []
    # Straight behind, past the limits: pi wraps to -pi (REP 103 wrap [-pi, pi), ptz_common.angles)
    # and clamps to the -175 deg stop, 5 deg short of the target's bearing.
    w.command(0, HeadCommand.absolute(math.pi, 0.0))
    w.advance(30.0)
    assert w.head_state(0).pan == pytest.approx(-175 * DEG)
    assert w.view().in_view[0, 0]                           # 5 deg off axis, well inside the view
