"""ONVIF backend without ROS: calibration, credentials, the onvif-zeep client against the fake
camera on 127.0.0.1 (faults, fallbacks, authentication, no password in logs), the controller
and the session worker."""
import logging
import math
import time

import pytest

from ptz_common import command as pt
from ptz_common.head import STATUS_FAULT, STATUS_OK, STATUS_STALE, HeadLimits, Mount
from ptz_common.optics import Optics
from ptz_pelco_driver.credentials import Credentials, CredentialsError, load_credentials
from ptz_pelco_driver.onvif_calibration import OnvifCalibration
from ptz_pelco_driver.onvif_client import OnvifClient, OnvifFault, OnvifLinkError
from ptz_pelco_driver.onvif_controller import Op, OnvifController, OnvifControllerConfig
from ptz_pelco_driver.onvif_emulator import FakeCameraConfig, FakeCameraServer, parse_duration
from ptz_pelco_driver.onvif_session import OnvifSession

D = math.radians
PASSWORD = 'pw-Very-Secret-4711'


@pytest.fixture
def camera():
    servers = []

    def make(**kw):
        srv = FakeCameraServer(FakeCameraConfig(**kw)).start()
        servers.append(srv)
        return srv
    yield make
    for srv in servers:
        srv.close()


def client_for(srv, user='', password='', **kw):
    return OnvifClient('127.0.0.1', srv.port, Credentials(user, password), timeout=2.0, **kw)


# ---- calibration and credentials ----------------------------------------------------------

def test_calibration_maps_generic_spaces_to_rep103():
    cal = OnvifCalibration()
    assert cal.pan_from_x(0.5) == pytest.approx(-math.pi / 2)   # x grows clockwise
    assert cal.pan_to_x(D(90)) == pytest.approx(-0.5)
    assert cal.tilt_from_y(-1) == pytest.approx(-math.pi / 2)
    assert cal.pan_velocity(D(5)) == pytest.approx(-0.5)         # CCW = negative x velocity
    assert cal.tilt_velocity(D(-20)) == -1.0                     # clamped
    assert cal.pan_rate_from_velocity(-0.5) == pytest.approx(D(5))
    assert cal.pan_translation(D(18)) == pytest.approx(-0.1)
    assert cal.zoom_from_norm(0.5) == pytest.approx(15.5) and cal.zoom_to_norm(30) == 1.0
    assert cal.pan_speed(D(5)) == pytest.approx(0.5)
    inv = OnvifCalibration(pan_at_x_minus1=-math.pi, pan_at_x_plus1=math.pi)
    assert inv.pan_velocity(D(5)) == pytest.approx(0.5)
    with pytest.raises(ValueError, match='two ends of an axis must map to different angles'):
        OnvifCalibration(tilt_at_y_minus1=0.3, tilt_at_y_plus1=0.3)
    with pytest.raises(ValueError, match='zoom_norm_points must lie in'):
        OnvifCalibration(zoom_norm_points=(0.0, 2.0))


def test_credentials_from_file_env_and_errors(tmp_path):
    f = tmp_path / 'cred'
    f.write_text(f'admin:{PASSWORD}\n')
    f.chmod(0o600)
    cred, warnings = load_credentials(str(f), 'IGNORED')
    assert (cred.username, cred.password, warnings) == ('admin', PASSWORD, [])
    assert PASSWORD not in repr(cred) and PASSWORD not in str(cred)
    f.write_text(f'# camera 3\nusername: op\npassword: "{PASSWORD}"\n')
    f.chmod(0o644)
    cred, warnings = load_credentials(str(f))
    assert (cred.username, cred.password) == ('op', PASSWORD)
    assert 'readable by others' in warnings[0]
    cred, _ = load_credentials('', 'CAM_CRED', environ={'CAM_CRED': f'u:{PASSWORD}:x'})
    assert (cred.username, cred.password) == ('u', f'{PASSWORD}:x')
    assert load_credentials('', 'CAM_CRED', environ={})[0].username == ''
    with pytest.raises(CredentialsError, match='No such file'):
        load_credentials(str(tmp_path / 'missing'))
    f.write_text('just-a-password\n')
    with pytest.raises(CredentialsError) as err:
        load_credentials(str(f))
    assert 'just-a-password' not in str(err.value)
    with pytest.raises(CredentialsError, match='expected "username:password"'):
        load_credentials('', 'CAM_CRED', environ={'CAM_CRED': 'nocolon'})


def test_parse_duration():
    assert parse_duration('PT0.500S') == 0.5
    assert parse_duration('PT1M2S') == 62.0
    assert parse_duration('P1DT1H') == 90000.0
    with pytest.raises(ValueError):
        parse_duration('1 second')


# ---- client against the fake camera ---------------------------------------------------------

def test_client_moves_the_fake_camera(camera):
    srv = camera()
    c = client_for(srv)
    summary = c.connect()
    assert 'profile profile_1' in summary and c.timeout_range == (0.1, 60.0)
    c.continuous_move(1.0, -1.0, 0.0, 0.3)
    time.sleep(0.5)
    st = c.get_status()
    assert st.x == pytest.approx(0.3 * 10 / 180, abs=0.004)     # stopped by the device Timeout
    assert st.y == pytest.approx(-0.3 * 10 / 90, abs=0.008) and st.moving is False
    c.absolute_move(0.01, 0.02, 0.1, 0.0, 0.0)
    time.sleep(0.5)
    st = c.get_status()
    assert (st.x, st.y, st.z) == (pytest.approx(0.01), pytest.approx(0.02), pytest.approx(0.1))
    c.relative_move(0.005, 0.0, None)
    time.sleep(0.3)
    assert c.get_status().x == pytest.approx(0.015)
    c.set_preset(4)
    c.absolute_move(0.0, 0.0, None, 0.0, 0.0)
    time.sleep(0.6)
    c.goto_preset(4)
    time.sleep(0.6)
    assert c.get_status().x == pytest.approx(0.015)
    c.remove_preset(4)
    with pytest.raises(OnvifFault, match='no preset named 4'):
        c.goto_preset(4)
    c.stop()


def test_space_and_timeout_faults_fall_back(camera):
    srv = camera(reject_spaces=True, reject_timeout=True)
    c = client_for(srv)
    c.connect()
    c.continuous_move(0.5, 0.0, 0.0, 1.0)
    assert not c.use_spaces and not c.use_timeout
    c.stop()
    c.absolute_move(0.1, 0.0, None, 0.5, 0.0)
    assert srv.camera.requests['AbsoluteMove'] == 1           # spaces were already off


def test_not_implemented_is_remembered(camera):
    srv = camera(unsupported=('RelativeMove', 'GetNode', 'GetConfigurationOptions'))
    c = client_for(srv)
    assert 'GetNode unavailable' in c.connect()
    with pytest.raises(OnvifFault) as err:
        c.relative_move(0.1, 0.0, None)
    assert err.value.kind == 'unsupported' and 'RelativeMove' in c.unsupported
    assert 'not implemented' in str(err.value)


def test_capabilities_are_probed_from_the_listed_spaces(camera):
    """A camera that lists no absolute or relative pan/tilt space can make no such move: the
    client knows at connect, before any move is tried (the controller then seeks by continuous
    moves); one that lists them all is taken at its word."""
    c = client_for(camera(unsupported=('AbsoluteMove', 'RelativeMove')))
    summary = c.connect()
    assert {'AbsoluteMove', 'RelativeMove'} <= c.unsupported
    assert 'no AbsoluteMove (no AbsolutePanTiltPositionSpace listed)' in summary
    full = client_for(camera())
    assert 'no AbsoluteMove' not in full.connect() and not full.unsupported


def test_authentication_digest_and_text(camera, caplog):
    srv = camera(username='admin', password=PASSWORD)
    caplog.set_level(logging.DEBUG)
    client_for(srv, 'admin', PASSWORD).connect()
    client_for(srv, 'admin', PASSWORD, password_digest=False).connect()
    with pytest.raises(OnvifFault) as err:
        client_for(srv, 'admin', 'wrong').connect()
    assert err.value.kind == 'auth' and 'not Authorized' in str(err.value)
    assert srv.camera.auth_failures == 1
    assert PASSWORD not in caplog.text


def test_password_text_would_leak_through_zeep_debug_logs_if_not_quieted(camera, caplog):
    # The guard in onvif_client matters: with PasswordText, zeep's transport logger prints the
    # envelope, password included, at DEBUG. This shows the check above can fail.
    srv = camera(username='admin', password=PASSWORD)
    c = client_for(srv, 'admin', PASSWORD, password_digest=False)
    c.connect()
    caplog.set_level(logging.DEBUG, logger='zeep.transports')
    c.get_status()
    assert PASSWORD in caplog.text


def test_unreachable_camera_is_a_link_error():
    with pytest.raises(OnvifLinkError, match='connect'):
        OnvifClient('127.0.0.1', 9, Credentials('', ''), timeout=0.5).connect()


# ---- controller -------------------------------------------------------------------------------

def controller(**kw):
    return OnvifController('cam0', OnvifControllerConfig(**kw), OnvifCalibration(),
                           HeadLimits(pan_min=D(-20), pan_max=D(20)), Optics(), Mount())


def test_controller_velocity_guard_and_deadman():
    ctl = controller()
    assert 'no fresh pan reading' in ctl.command(pt.HeadCommand(pt.MODE_VELOCITY, pan_rate=0.1, duration=1), 0).error
    ctl.on_status(OnvifCalibration().pan_to_x(D(19.5)), 0.0, 0.0, False, 0.0)
    res = ctl.command(pt.HeadCommand(pt.MODE_VELOCITY, pan_rate=D(5), tilt_rate=D(1), duration=3.0), 0.0)
    (op,) = res.ops
    assert op.name == 'continuous' and op.args['vx'] == 0.0        # pan blocked at +20 deg
    assert op.args['vy'] == pytest.approx(D(1) / D(10)) and op.args['timeout'] == 1.0
    assert 'pan at the configured limit' in res.notes[0]
    assert ctl.tick(0.2) == []
    assert [o.name for o in ctl.tick(0.45)] == ['continuous']       # refresh of the device timeout
    assert [o.name for o in ctl.tick(0.55)] == ['stop'] and 'deadman' in ctl.last_event


def test_controller_relative_has_an_absolute_fallback_and_clamps():
    ctl = controller()
    assert ctl.command(pt.HeadCommand(pt.MODE_RELATIVE, pan=0.1), 0.0).error
    ctl.on_status(0.0, 0.0, 0.0, False, 0.0)
    res = ctl.command(pt.HeadCommand(pt.MODE_RELATIVE, pan=D(30), tilt=D(5)), 0.1)
    (op,) = res.ops
    assert op.name == 'relative' and op.fallback.name == 'absolute'
    assert op.args['dx'] == pytest.approx(-2 * D(20) / (2 * math.pi))   # clamped to +20 deg
    assert OnvifCalibration().pan_from_x(op.fallback.args['x']) == pytest.approx(D(20))
    assert 'target clamped to the configured limits' in res.notes
    res = ctl.command(pt.HeadCommand(pt.MODE_ABSOLUTE, pan=0.0, tilt=0.0, pan_rate=D(5)), 0.2)
    assert res.ops[0].args['speed_x'] == pytest.approx(0.5)


def test_controller_state_and_presets():
    ctl = controller(stale_timeout=0.5)
    st = ctl.state(0.0, 100.0, True, '')
    assert st.status == STATUS_STALE and math.isnan(st.pan)
    ctl.on_status(-0.5, 0.25, 0.0, True, 1.0)
    st = ctl.state(1.1, 100.0, True, '')
    assert st.status == STATUS_OK and st.pan == pytest.approx(math.pi / 2) and st.moving
    assert st.stamp == pytest.approx(101.0) and st.pan_max == pytest.approx(D(20))
    assert ctl.state(1.1, 0.0, False, 'refused').status == STATUS_FAULT
    assert ctl.command(pt.HeadCommand(pt.MODE_PRESET_SET, preset=3), 0).ops == [Op('set_preset', {'n': 3})]
    assert 'preset: must be an integer 1..255' in ctl.command(pt.HeadCommand(pt.MODE_PRESET_GOTO, preset=0), 0).error


@pytest.mark.parametrize('cmd,needle', [
    # the one rule set of ptz_common.command: ONVIF presets "1".."255" like Pelco-D's
    (pt.HeadCommand.preset_set(256), 'preset: must be an integer 1..255 in MODE_PRESET_SET (got 256)'),
    (pt.HeadCommand.preset_goto(256), 'preset: must be an integer 1..255 in MODE_PRESET_GOTO (got 256)'),
    (pt.HeadCommand.absolute(0.0, 0.0, zoom=2.0, zoom_rate=-0.2), 'zoom_rate: a speed cap must be >= 0'),
    (pt.HeadCommand(pt.MODE_VELOCITY, pan_rate=0.1), 'duration: must be > 0 s'),
])
def test_controller_refuses_with_the_field_and_sends_nothing(cmd, needle):
    ctl = controller()
    ctl.on_status(0.0, 0.0, 0.0, False, 0.0)
    res = ctl.command(cmd, 0.0)
    assert res.error and needle in res.error and res.ops == []


# ---- session ----------------------------------------------------------------------------------

def wait_for(pred, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def test_session_polls_executes_falls_back_and_reconnects(camera):
    srv = camera(unsupported=('RelativeMove',))
    port = srv.port
    links, statuses, faults = [], [], []
    session = OnvifSession(lambda: OnvifClient('127.0.0.1', port, Credentials('', ''), timeout=0.5),
                           poll_period=0.05, on_link=lambda up, m: links.append(up),
                           on_status=lambda st, t: statuses.append(st),
                           on_fault=lambda *a: faults.append(a), reconnect_min=0.05, reconnect_max=0.2).start()
    try:
        assert wait_for(lambda: statuses, 5.0)
        session.submit([Op('relative', {'dx': 0.01, 'dy': 0.0, 'dz': None},
                           fallback=Op('absolute', {'x': 0.02, 'y': 0.0, 'z': None, 'speed_x': 0, 'speed_y': 0}))])
        assert wait_for(lambda: abs(statuses[-1].x - 0.02) < 1e-6, 3.0), statuses[-1]
        assert session.counts['absolute'] == 1 and not faults
        srv.close()
        assert wait_for(lambda: links[-1] is False, 3.0)
        session.submit([Op('stop')])
        assert session.counts['dropped_offline'] == 1
        srv2 = FakeCameraServer(FakeCameraConfig(start_x=0.3), port=port).start()
        try:
            assert wait_for(lambda: links[-1] is True and abs(statuses[-1].x - 0.3) < 1e-6, 5.0)
        finally:
            session.close([Op('stop')])
            srv2.close()
        assert srv2.camera.requests.get('Stop', 0) == 1
    finally:
        session.close()
