"""ptz_common: the pinhole camera model, checked against hand geometry."""
import math

import numpy as np
import pytest

from ptz_common.camera_model import PinholeView, basis, pixel_rays
from ptz_common.detection import Detection, annotate_rays
from ptz_common.head import HeadState


def head(**kw):
    base = dict(pan=0.0, tilt=0.0, zoom=1.0, hfov=math.radians(60), vfov=2 * math.atan(math.tan(math.radians(30)) * 9 / 16),
                mount_x=0.0, mount_y=0.0, mount_z=6.0, mount_yaw=0.0)
    base.update(kw)
    return HeadState(**base)


def test_basis_is_orthonormal_and_right_handed():
    a = basis(np.array([0.3, -2.0]), np.array([-0.2, 0.4]))
    for m in a:
        assert np.allclose(m @ m.T, np.eye(3))
        assert np.allclose(np.cross(m[0], m[1]), m[2])   # right x down = forward


def test_centre_pixel_is_the_optical_axis():
    v = PinholeView.from_state(head(pan=0.4, tilt=-0.1, mount_yaw=1.0), 640, 360)
    assert v.angles(320, 180) == pytest.approx((1.4, -0.1))


def test_image_edges_are_half_the_fov_and_right_is_clockwise():
    h = head()
    v = PinholeView.from_state(h, 640, 360)
    b, e = v.angles(640, 180)
    assert b == pytest.approx(-h.hfov / 2) and e == pytest.approx(0.0, abs=1e-12)
    b, e = v.angles(320, 0)
    assert e == pytest.approx(h.vfov / 2)


def test_ground_point_and_projection_round_trip():
    h = head(tilt=-0.3, pan=0.2, mount_x=5.0, mount_y=-3.0)
    v = PinholeView.from_state(h, 1920, 1080)
    g = v.ground(1000.0, 900.0)
    assert g[2] == 0.0
    u, vv, front = v.pixel(np.array(g))
    assert bool(front) and (float(u), float(vv)) == pytest.approx((1000.0, 900.0))
    assert v.ground(960.0, 0.0) is None or v.ground(960.0, 0.0)[2] == 0.0
    # a ray above the horizon never meets the ground
    up = PinholeView.from_state(head(tilt=0.3), 640, 360)
    assert up.ground(320, 180) is None


def test_hand_computed_foot_point():
    # Looking straight along +x, tilted down by atan(6/30): the centre ray hits (30, 0, 0).
    h = head(tilt=-math.atan2(6.0, 30.0))
    assert PinholeView.from_state(h, 640, 360).ground(320, 180) == pytest.approx((30.0, 0.0, 0.0))


def test_offsets_and_in_view():
    h = head(pan=0.1)
    v = PinholeView.from_state(h)
    assert v.offsets(0.1, 0.0) == pytest.approx((0.0, 0.0))
    x, y = v.offsets(0.1 - h.hfov / 4, 0.0)
    assert x == pytest.approx(0.5 * math.tan(h.hfov / 4) / math.tan(h.hfov / 2))
    assert v.in_view(0.1, 0.0) and not v.in_view(0.1 + h.hfov, 0.0)
    assert v.offsets(0.1 + math.pi, 0.0) == (None, None)


def test_rays_broadcast_like_single_calls():
    v = PinholeView.from_state(head(tilt=-0.2), 640, 360)
    us, vs = np.array([10.0, 320.0, 600.0]), np.array([300.0, 180.0, 50.0])
    b, e, g, hits = pixel_rays(us, vs, v.position, v.axes, v.fx, 640, 360, v.fy)
    for i in range(3):
        assert (b[i], e[i]) == pytest.approx(v.angles(us[i], vs[i]))
    d = v.ray(us, vs)
    assert np.allclose(np.linalg.norm(d, axis=-1), 1.0)


def test_annotate_rays_uses_the_foot_and_skips_cut_boxes():
    h = head(tilt=-math.atan2(6.0, 30.0))
    dets = [Detection('person', 0.5, 320, 170, 10, 20, 640, 360),
            Detection('person', 0.5, 320, 350, 10, 20, 640, 360)]   # cut by the bottom border
    a, cut = annotate_rays(h, dets)
    assert (a.bearing, a.elevation) == pytest.approx(PinholeView.from_state(h, 640, 360).angles(320, 170))
    assert a.ground == pytest.approx((30.0, 0.0, 0.0))      # bottom edge at the centre row
    assert cut.ground is None and math.isfinite(cut.bearing)
