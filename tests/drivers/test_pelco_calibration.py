"""REP 103 <-> Pelco-D unit conversions, speed tables, zoom tables; the head model (limits,
optics, mount) the driver nodes build from their parameters, and its errors."""
import math

import pytest

from ptz_common import defaults
from ptz_common.head import HeadLimits, Mount
from ptz_pelco_driver.onvif_calibration import OnvifCalibration
from ptz_pelco_driver.onvif_emulator import FakeCameraConfig
from ptz_pelco_driver.pelco_calibration import PelcoCalibration
from ptz_pelco_driver.pelco_emulator import HeadConfig
from ptz_pelco_driver.ros.head_params import MODEL_SPECS, build_model
from ptz_pelco_driver.ros.params import ConfigError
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


@pytest.mark.parametrize('points', [(D(0.1), D(10.0)), (D(0.1), D(0.5), D(2.0), D(40.0))])
def test_at_most_speed_codes_are_the_fastest_not_above_the_rate(points):
    idx = (1.0, 63.0) if len(points) == 2 else (1.0, 10.0, 32.0, 63.0)
    cal = PelcoCalibration(speed_index_points=idx, pan_speed_points=points, tilt_speed_points=points,
                           turbo_pan_speed=points[-1] * 2)
    table = cal._pan_speed
    for deg in (0.1, 0.13, 0.5, 0.77, 3.3, 9.99, 10.0, 39.0, 80.0):
        rate = D(deg)
        code, turbo, achieved = cal.pan_motion(-rate, at_most=True)
        assert not turbo and 0 < code <= 63 and 0 < -achieved <= rate + 1e-12
        if code < 63:           # the next byte up would be too fast
            assert table(code + 1) > rate
        tcode, tachieved = cal.tilt_motion(rate, at_most=True)
        assert tcode == code and tachieved == pytest.approx(-achieved)
    assert cal.pan_motion(D(0.09), at_most=True) == (0, False, 0.0)   # below the slowest speed
    assert cal.tilt_motion(-D(0.09), at_most=True) == (0, 0.0)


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


def model_params(**overrides):
    v = {spec.name: spec.default for spec in MODEL_SPECS}
    v.update(overrides)
    return v


def test_default_parameters_build_the_paper_camera():
    limits, optics, mount = build_model(model_params())
    assert limits == HeadLimits() and mount == Mount()
    assert (limits.pan_max, limits.tilt_max, limits.zoom_max) == (D(175), D(35), 30.0)
    assert mount.z == defaults.MOUNT_HEIGHT
    assert optics.hfov(1.0) == pytest.approx(D(60))
    # ptz_common's ideal lens: tan(hfov/2) shrinks as 1/zoom, so 30x is 2.205 deg (the driver's
    # old default table said 2.2 deg; it took the 2.2 from the paper's rounded figure)
    assert optics.hfov(30.0) == pytest.approx(D(2.2050434), rel=1e-6)
    for z in (2.0, 5.0, 10.0, 30.0):
        assert math.tan(optics.hfov(z) / 2) == pytest.approx(math.tan(D(30)) / z, rel=1e-12)
    assert optics.vfov(1.0) == pytest.approx(2 * math.atan(math.tan(D(30)) * 9 / 16))
    fovs = [optics.hfov(z) for z in (1, 2, 5, 10, 20, 30)]
    assert fovs == sorted(fovs, reverse=True)
    assert optics.hfov(60.0) == optics.hfov(30.0)     # clamped beyond the table


def test_a_measured_fov_table_interpolates_ln_tan_in_ln_zoom():
    # A real lens measured at three zooms (the README's calibration step). Between points the
    # law is ln tan(hfov/2) linear in ln zoom; the driver's old law (focal length linear in zoom)
    # gave a slightly wider view between the points: 15.89 deg instead of 15.86 deg at 4x here.
    _, optics, _ = build_model(model_params(fov_zoom_points=(1.0, 10.0, 30.0),
                                            hfov_points=(D(58.0), D(6.4), D(2.3))))
    assert optics.hfov(10.0) == pytest.approx(D(6.4))
    lt = [math.log(math.tan(D(h) / 2)) for h in (58.0, 6.4)]
    want = 2 * math.atan(math.exp(lt[0] + (lt[1] - lt[0]) * math.log(4.0) / math.log(10.0)))
    assert optics.hfov(4.0) == pytest.approx(want, rel=1e-12)
    f = [1 / math.tan(D(h) / 2) for h in (58.0, 6.4)]
    old = 2 * math.atan(1 / (f[0] + (f[1] - f[0]) * 3.0 / 9.0))
    assert math.degrees(want) == pytest.approx(15.860, abs=5e-4)
    assert math.degrees(old) == pytest.approx(15.891, abs=5e-4)


@pytest.mark.parametrize('overrides,needle', [
    (dict(pan_min=1.0, pan_max=0.5), r'parameter error: limits: pan_min \(1.0\) must be < pan_max'),
    (dict(pan_max=4.0), r'pan_min/pan_max must lie within \[-pi, pi\]'),
    (dict(tilt_max=math.inf), 'limits: tilt_max must be a finite number'),
    (dict(mount_x=math.nan), 'mount: x must be a finite number'),
    (dict(hfov_points=(D(200), D(2))), r'optics: hfov_points must lie in \(0, pi\)'),
    (dict(hfov_points=(D(2), D(60))), 'optics: hfov_points must strictly decrease with zoom'),
    (dict(fov_zoom_points=(1.0, 10.0, 30.0)), 'optics: needs two or more points and as many zoom as hfov'),
    (dict(aspect_ratio=0.0), 'optics: aspect_ratio must be > 0'),
])
def test_bad_model_parameters_are_named(overrides, needle):
    with pytest.raises(ConfigError, match=needle):
        build_model(model_params(**overrides), 'parameter error: ')


def test_clamping_uses_the_configured_limits():
    limits, _, _ = build_model(model_params(pan_min=D(-20), pan_max=D(20)))
    assert limits.clamp_pan(D(200)) == D(20) and limits.clamp_tilt(D(-90)) == D(-35)
    assert limits.clamp_zoom(0.5) == 1.0


def test_default_calibrations_and_emulated_heads_are_the_paper_camera():
    # One copy of the camera values (ptz_common.defaults): the default calibrations describe the
    # default emulated heads, so a driver with no parameters drives an emulator with no options.
    cal, onvif = PelcoCalibration(), OnvifCalibration()
    assert cal.max_pan_rate == cal.max_tilt_rate == defaults.MAX_PAN_RATE
    assert cal.zoom_range == onvif.zoom_range == defaults.ZOOM_LIMITS
    assert cal.zoom_traverse_s == onvif.zoom_traverse_s == defaults.ZOOM_TIME
    assert onvif.max_pan_rate == onvif.max_tilt_rate == defaults.MAX_TILT_RATE
    head = HeadConfig()
    assert D(head.pan_limits_deg[1]) == pytest.approx(defaults.PAN_LIMITS[1])
    assert D(head.tilt_limits_deg[0]) == pytest.approx(defaults.TILT_LIMITS[0])
    assert D(head.speed_deg_s_points[-1]) == pytest.approx(defaults.MAX_PAN_RATE)
    assert head.zoom_traverse_s == defaults.ZOOM_TIME
    fake = FakeCameraConfig()
    assert onvif.pan_from_x(fake.pan_range[0]) == pytest.approx(-defaults.PAN_LIMITS[0])  # x grows clockwise
    assert onvif.tilt_from_y(fake.tilt_range[1]) == pytest.approx(defaults.TILT_LIMITS[1])
    assert onvif.pan_rate_from_velocity(1.0) == pytest.approx(-fake.pan_speed * math.pi)
    assert fake.zoom_speed * defaults.ZOOM_TIME == pytest.approx(1.0)


def test_table_inverse_and_validation():
    t = Table((0, 10), (100, 0), name='falling')
    assert t(2.5) == 75 and t.inverse(75) == 2.5 and t(-5) == 100
    with pytest.raises(ValueError, match='falling2: y values must be strictly monotonic'):
        Table((0, 1, 2), (0, 1, 0), name='falling2')
    with pytest.raises(ValueError, match='x values must be strictly increasing'):
        Table((0, 0), (0, 1))
