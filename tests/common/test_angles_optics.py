"""ptz_common: the one wrap convention and the one zoom -> FOV law."""
import math

import numpy as np
import pytest

from ptz_common import defaults as D
from ptz_common.angles import angle_between, bearing_to_point, direction, ray_angles, wrap, wrap_array
from ptz_common.optics import Optics, tan_half_hfov_loglinear


@pytest.mark.parametrize('a, want', [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi),
                                     (3 * math.pi / 2, -math.pi / 2), (-3 * math.pi, -math.pi),
                                     (7.0, 7.0 - 2 * math.pi)])
def test_wrap_is_half_open_minus_pi_to_pi(a, want):
    assert wrap(a) == pytest.approx(want)
    assert float(wrap_array(a)) == pytest.approx(want)


def test_wrap_array_matches_scalar():
    xs = np.linspace(-20, 20, 401)
    assert np.allclose(wrap_array(xs), [wrap(x) for x in xs])
    assert np.all((wrap_array(xs) >= -math.pi) & (wrap_array(xs) < math.pi))


def test_directions_and_angles():
    for b, e in [(0.3, -0.2), (-2.5, 0.4), (math.pi - 1e-3, 0.0)]:
        assert ray_angles(direction(b, e)) == pytest.approx((b, e))
    assert angle_between(0.1, 0.0, 0.1, 0.0) == 0.0
    assert angle_between(0.0, 0.0, 1e-7, 0.0) == pytest.approx(1e-7, rel=1e-6)  # tiny angles exact
    assert angle_between(0.0, 0.0, math.pi, 0.0) == pytest.approx(math.pi)
    assert bearing_to_point((0, 0, 6), (10, 10, 6)) == pytest.approx((math.pi / 4, 0.0))


def test_ideal_optics_is_tan_over_zoom():
    o = Optics()
    for z in (1.0, 2.0, 7.3, 30.0):
        assert math.tan(o.hfov(z) / 2) == pytest.approx(math.tan(D.HFOV_WIDE / 2) / z)
        assert math.tan(o.vfov(z) / 2) == pytest.approx(math.tan(o.hfov(z) / 2) * 9 / 16)
        assert o.zoom_for_hfov(o.hfov(z)) == pytest.approx(z)
        assert o.focal_px(z, 1920) == pytest.approx(960 * z / math.tan(D.HFOV_WIDE / 2))
    assert o.hfov(0.5) == pytest.approx(D.HFOV_WIDE)       # clamped at the ends
    assert o.hfov(100.0) == pytest.approx(D.HFOV_TELE)
    assert np.allclose(o.hfov(np.array([1.0, 30.0])), [D.HFOV_WIDE, D.HFOV_TELE])


def test_measured_table_interpolates_log_log_between_points():
    o = Optics((1.0, 10.0, 20.0), (math.radians(60), math.radians(7), math.radians(3)))
    assert o.hfov(10.0) == pytest.approx(math.radians(7))
    mid = math.sqrt(10.0 * 20.0)          # halfway in ln zoom ...
    want = math.sqrt(math.tan(math.radians(3.5)) * math.tan(math.radians(1.5)))
    assert math.tan(o.hfov(mid) / 2) == pytest.approx(want)   # ... is halfway in ln tan
    with pytest.raises(ValueError, match='two-point'):
        o.loglinear()


def test_loglinear_form_equals_the_table_law():
    o = Optics.ideal(math.radians(55), (1.0, 20.0))
    lt, slope = o.loglinear()
    lz = np.log(np.array([1.0, 3.0, 20.0]))
    assert np.allclose(tan_half_hfov_loglinear(lt, slope, lz, 0.0), o.tan_half_hfov(np.exp(lz)))


@pytest.mark.parametrize('kw, match', [
    (dict(zoom_points=(1.0,), hfov_points=(1.0,)), 'two or more'),
    (dict(zoom_points=(2.0, 1.0), hfov_points=(1.0, 0.5)), 'strictly increasing'),
    (dict(zoom_points=(1.0, 2.0), hfov_points=(0.5, 1.0)), 'strictly decrease'),
    (dict(zoom_points=(1.0, 2.0), hfov_points=(4.0, 1.0)), r'\(0, pi\)'),
    (dict(zoom_points=(1.0, math.nan), hfov_points=(1.0, 0.5)), 'finite'),
    (dict(aspect_ratio=0.0), 'aspect_ratio'),
])
def test_bad_optics_tables_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        Optics(**kw)


def test_success_rule_needs_consecutive_frames():
    from ptz_common.success import SuccessRule
    rule = SuccessRule(0.9, 3)
    streak, seen = 0, []
    for c in (0.95, 0.92, 0.5, 0.91, 0.93, 0.90, 0.99):
        streak = rule.update(streak, c)
        seen.append(rule.confirmed(streak))
    assert seen == [False, False, False, False, False, True, True]
    arr = rule.update(np.array([[2, 0], [1, 5]]), np.array([[0.95, 0.95], [0.2, 0.9]]))
    assert arr.tolist() == [[3, 1], [0, 6]]
    assert rule.confirmed(arr).tolist() == [[True, False], [False, True]]
    with pytest.raises(ValueError, match='confirm_frames'):
        SuccessRule(0.9, 0)
    with pytest.raises(ValueError, match='threshold'):
        SuccessRule(1.5, 3)
