"""REP 103 <-> Pelco-D unit conversions, speed tables, zoom/FOV tables and limit validation."""
import math

import pytest

from ptz_pelco_driver.head_model import Limits, Mount, Optics
from ptz_pelco_driver.pelco_calibration import PelcoCalibration
from ptz_pelco_driver.tables import Table

D = math.radians


def test_default_upright_head_pan_counts_clockwise():
    cal = PelcoCalibration()
    # REP 103 +10 deg is counter-clockwise (left); the head counts right, so it is head -10 deg,
    # sent as 36000 - 1000.
    assert cal.pan_to_wire(D(10)) == 35000
    assert cal.pan_to_wire(D(-90)) == 9000
    assert cal.pan_from_wire(35000) == pytest.approx(D(10))
    assert cal.pan_from_wire(9000) == pytest.approx(D(-90))


def test_tilt_below_horizon_wraps_to_36000_minus_x():
    cal = PelcoCalibration()
    assert cal.tilt_to_wire(D(-10)) == 35000
    assert cal.tilt_to_wire(D(20)) == 2000
    assert cal.tilt_from_wire(35000) == pytest.approx(D(-10))
    assert cal.tilt_from_wire(2000) == pytest.approx(D(20))


def test_offsets_and_inversion_round_trip():
    cal = PelcoCalibration(pan_offset=D(30), tilt_offset=D(-2), pan_inverted=False, tilt_inverted=True)
    for pan in (-170, -30, 0, 29.99, 45, 170):
        assert cal.pan_from_wire(cal.pan_to_wire(D(pan))) == pytest.approx(D(pan), abs=D(0.006))
    for tilt in (-35, -2, 0, 10, 35):
        assert cal.tilt_from_wire(cal.tilt_to_wire(D(tilt))) == pytest.approx(D(tilt), abs=D(0.006))
    assert cal.pan_to_wire(D(30)) == 0            # the offset is REP 103 pan at head zero
    assert cal.tilt_to_wire(D(-12)) == 1000       # inverted: head +10 deg is REP 103 -10 - 2


def test_speed_codes_follow_the_table_and_direction():
    cal = PelcoCalibration()
    code, turbo, achieved = cal.pan_motion(D(10))
    assert (code, turbo) == (-63, False)          # + (left, CCW) is "left" on an upright head
    assert achieved == pytest.approx(D(10))
    code, _, achieved = cal.pan_motion(D(-5))
    assert code > 0 and abs(code - 32) <= 1 and achieved == pytest.approx(D(-5), rel=0.03)
    assert cal.tilt_motion(D(0.1)) == (1, pytest.approx(D(0.1)))
    assert cal.tilt_motion(D(-10))[0] == -63
    assert cal.pan_motion(D(0.01)) == (0, False, 0.0)     # below half the slowest speed


def test_nonlinear_speed_table_picks_nearest_speed():
    cal = PelcoCalibration(speed_index_points=(1, 32, 63),
                           pan_speed_points=(D(0.1), D(2.0), D(40.0)),
                           tilt_speed_points=(D(0.1), D(1.0), D(20.0)))
    code, _, achieved = cal.pan_motion(D(-2.0))
    assert code == 32 and achieved == pytest.approx(D(-2.0))
    code, _, achieved = cal.pan_motion(D(-21.0))
    assert abs(achieved - D(-21.0)) <= D(0.62)


def test_turbo_only_when_enabled_and_closer():
    assert PelcoCalibration().pan_motion(D(30))[1] is False
    cal = PelcoCalibration(turbo_pan_speed=D(30))
    assert cal.max_pan_rate == pytest.approx(D(30))
    code, turbo, achieved = cal.pan_motion(D(-28))
    assert turbo and code == 1 and achieved == pytest.approx(D(-30))
    assert cal.pan_motion(D(-12))[1] is False


def test_zoom_tables():
    cal = PelcoCalibration(zoom_raw_points=(0, 32768, 65535), zoom_factor_points=(1, 5, 30))
    assert cal.zoom_from_raw(0) == 1 and cal.zoom_from_raw(65535) == 30
    assert cal.zoom_from_raw(32768) == pytest.approx(5)
    assert cal.zoom_to_raw(5) == 32768
    assert cal.zoom_motion(0.0) == (0, 0)
    assert cal.zoom_motion(1.0) == (1, 3)
    assert cal.zoom_motion(-0.2) == (-1, 0)
    assert cal.zoom_motion(0.6) == (1, 2)


@pytest.mark.parametrize('kwargs,needle', [
    (dict(speed_index_points=(0, 63)), 'speed_index_points must lie in 1..63'),
    (dict(pan_speed_points=(0.5, 0.1)), 'pan_speed points must be positive and increasing'),
    (dict(pan_speed_points=(0.1,)), 'needs two or more points'),
    (dict(zoom_raw_points=(0, 70000)), 'zoom_raw_points must lie in 0..65535'),
    (dict(turbo_pan_speed=-1.0), 'turbo_pan_speed must be >= 0'),
    (dict(pan_offset=math.nan), 'pan_offset must be finite'),
])
def test_bad_calibration_is_named(kwargs, needle):
    with pytest.raises(ValueError, match=needle.replace('(', r'\(').replace(')', r'\)')):
        PelcoCalibration(**kwargs)


def test_optics_fov_table():
    op = Optics()
    assert op.hfov(1.0) == pytest.approx(D(60))
    assert op.hfov(30.0) == pytest.approx(D(2.2))
    # an ideal lens: focal length proportional to zoom
    assert math.tan(op.hfov(1.0) / 2) / math.tan(op.hfov(10.0) / 2) == pytest.approx(
        1 + 9 * (math.tan(D(30)) / math.tan(D(1.1)) - 1) / 29, rel=1e-6)
    assert op.vfov(1.0) == pytest.approx(2 * math.atan(math.tan(D(30)) * 9 / 16))
    fovs = [op.hfov(z) for z in (1, 2, 5, 10, 20, 30)]
    assert fovs == sorted(fovs, reverse=True)
    with pytest.raises(ValueError, match='hfov_points must lie in'):
        Optics(hfov_points=(D(200), D(2)))


def test_limits_validation_and_clamping():
    lim = Limits()
    assert lim.clamp_pan(D(200)) == lim.pan_max and lim.clamp_tilt(D(-90)) == lim.tilt_min
    assert lim.clamp_zoom(0.5) == 1.0
    with pytest.raises(ValueError, match=r'pan_min .* must be < pan_max'):
        Limits(pan_min=1.0, pan_max=0.5)
    with pytest.raises(ValueError, match='within \\[-pi, pi\\]'):
        Limits(pan_max=4.0)
    with pytest.raises(ValueError, match='must be finite'):
        Limits(tilt_max=math.inf)
    with pytest.raises(ValueError, match='must be finite'):
        Mount(x=math.nan)


def test_table_inverse_and_validation():
    t = Table((0, 10), (100, 0), name='falling')
    assert t(2.5) == 75 and t.inverse(75) == 2.5 and t(-5) == 100
    with pytest.raises(ValueError, match='falling2: y values must be strictly monotonic'):
        Table((0, 1, 2), (0, 1, 0), name='falling2')
    with pytest.raises(ValueError, match='x values must be strictly increasing'):
        Table((0, 0), (0, 1))
