"""onvif_driver_node against the onvif_emulator executable (a fake ONVIF camera on 127.0.0.1):
commands over topics move it, GetStatus comes back on ptz/state, limits hold, the camera's
"not implemented" / "space not supported" faults are tolerated, a killed commander leaves it
stopped within 1 s, and the password never reaches the logs."""
import math
import re
import sys
import time
from pathlib import Path

import pytest
from ptz_interfaces.msg import PtzCommand, PtzState

import harness
from drivers.driver_topics import cmd, last_refused
from drivers.emulator_status import read_status, wait_status

pytestmark = pytest.mark.slow

D = math.radians
PASSWORD = 'Onvif-Pa55-not-for-logs'
TOOLS = Path(__file__).resolve().parent / 'tools'
# default calibration: x = -1..1 is +180..-180 deg pan, y = -1..1 is -90..+90 deg tilt
LIMITS = {'pan_min': D(-30.0), 'pan_max': D(30.0), 'tilt_min': D(-10.0), 'tilt_max': D(20.0)}


def pan_deg(st):      # REP 103 pan of the fake camera's generic x
    return -180.0 * st['x']


def tilt_deg(st):
    return 90.0 * st['y']


@pytest.fixture
def rig(launch, tmp_path, monkeypatch):
    cred = tmp_path / 'camera.cred'
    cred.write_text(f'admin:{PASSWORD}\n')
    cred.chmod(0o600)
    status = tmp_path / 'camera.json'
    monkeypatch.setenv('PTZ_ONVIF_CREDENTIALS', f'admin:{PASSWORD}')

    def start_camera(*extra):
        proc = launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_emulator'), '--port', '0',
                           '--credentials-file', cred, '--status', status, *extra], name='camera')
        assert proc.wait_for_log('listening on', 10.0), proc.log()
        return proc, int(re.search(r'127\.0\.0\.1:(\d+)', proc.log()).group(1))

    def start_driver(port, name='driver', **params):
        p = dict(host='127.0.0.1', port=port, poll_rate=10.0, **LIMITS)
        p.update(params)
        config = harness.INSTALL / 'ptz_pelco_driver' / 'share' / 'ptz_pelco_driver' / 'config'
        cmd = [harness.executable('ptz_pelco_driver', 'onvif_driver_node'),
               '--ros-args', '--params-file', config / 'onvif_driver_node.yaml',
               *harness.ros_args(p, namespace='/cam0'), '--log-level', 'debug']
        return launch.cmd(cmd, name=name)

    return start_camera, start_driver, status


def ok_state(ros, timeout=20.0, predicate=lambda m: True):
    return ros.wait_for_message(PtzState, '/cam0/ptz/state', timeout,
                                predicate=lambda m: m.status == PtzState.STATUS_OK and predicate(m))


def test_commands_move_the_camera_limits_hold_and_no_password_in_logs(ros, rig):
    start_camera, start_driver, status = rig
    camera, port = start_camera()
    driver = start_driver(port)
    first = ok_state(ros)
    assert first.camera_id == 'cam0' and first.pan == pytest.approx(0.0, abs=1e-6)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(6), tilt_rate=D(4), duration=0.3))
        ros.spin_for(0.1)
    pub.publish(cmd(PtzCommand.MODE_STOP))
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    assert pan_deg(st) == pytest.approx(6.0, abs=1.5) and tilt_deg(st) == pytest.approx(4.0, abs=1.0)
    ok_state(ros, predicate=lambda m: abs(m.pan - D(pan_deg(st))) < D(0.1) and not m.moving)
    # absolute beyond the limits: clamped to +30 / -10 deg
    pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(120.0), tilt=D(-50.0), zoom=8.0))
    state = ok_state(ros, timeout=15.0, predicate=lambda m: abs(m.pan - D(30)) < D(0.1)
                     and abs(m.tilt - D(-10)) < D(0.1) and abs(m.zoom - 8.0) < 0.05)
    # ptz_common's default (ideal) lens: tan(hfov/2) = tan(30 deg) / zoom
    assert math.tan(state.hfov / 2) == pytest.approx(math.tan(D(30)) / state.zoom, rel=1e-6)
    # The fake camera writes its status file on its own schedule, so the file may be a few ms
    # behind the GetStatus answer that produced ptz/state: wait for it to show the arrival.
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    assert pan_deg(st) == pytest.approx(30.0, abs=0.01) and tilt_deg(st) == pytest.approx(-10.0, abs=0.01)
    # keep driving up and further left at full rate: the guard holds tilt at +20 and pan at +30
    worst = -math.inf
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=1.0, tilt_rate=1.0, duration=0.5))
        ros.spin_for(0.1)
        worst = max(worst, tilt_deg(read_status(status)))
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    assert max(worst, tilt_deg(st)) <= 20.0 and tilt_deg(st) > 17.0
    assert pan_deg(st) == pytest.approx(30.0, abs=0.01)
    assert st['auth_failures'] == 0 and st['requests']['ContinuousMove'] > 5
    # preset 256 is outside ptz_common's 1..255: refused with the reason on /diagnostics, and
    # the camera never hears of it
    pub.publish(cmd(PtzCommand.MODE_PRESET_SET, preset=256))
    refused = last_refused(ros, lambda v: 'preset' in v)
    assert 'preset: must be an integer 1..255 in MODE_PRESET_SET (got 256)' in refused
    assert 'SetPreset' not in read_status(status)['requests']
    assert driver.stop() == 0
    log = driver.log()
    assert '[DEBUG]' in log and 'credentials: admin from environment variable' in log
    assert PASSWORD not in log and PASSWORD not in camera.log()


@pytest.mark.parametrize('repeat_hz,duration', [(0.0, 30.0), (10.0, 0.3)],
                         ids=['one-long-command', 'repeated-short-commands'])
def test_killed_commander_leaves_the_camera_stopped_within_1s(ros, rig, launch, repeat_hz, duration):
    start_camera, start_driver, status = rig
    _, port = start_camera()
    start_driver(port, command_timeout=0.5)
    ok_state(ros)
    commander = launch.cmd([sys.executable, TOOLS / 'commander.py', '/cam0/ptz/cmd', str(D(-8)),
                            str(duration), str(repeat_hz)], name='commander')
    assert commander.wait_for_log('SENT', 15.0), commander.log()
    wait_status(status, lambda s: s['moving'], 3.0)
    time.sleep(0.35)
    # Under load a 0.3 s command can lapse just before its re-send arrives: make sure the
    # camera is moving at the moment of the kill, so the stop measured below is the deadman's.
    wait_status(status, lambda s: s['moving'], 3.0)
    t_kill = time.monotonic()
    commander.kill()
    st = wait_status(status, lambda s: not s['moving'] and s['time'] > t_kill, 3.0)
    print(f'camera stopped {st["time"] - t_kill:.3f} s after SIGKILL of the commander')
    assert st['time'] - t_kill < 1.0


def test_not_implemented_and_space_not_supported_are_tolerated(ros, rig):
    start_camera, start_driver, status = rig
    _, port = start_camera('--unsupported', 'RelativeMove,GetNode', '--reject-spaces', '--reject-timeout')
    start_driver(port)
    ok_state(ros)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    pub.publish(cmd(PtzCommand.MODE_RELATIVE, pan=D(10.0), tilt=D(5.0)))   # falls back to AbsoluteMove
    ok_state(ros, timeout=10.0, predicate=lambda m: abs(m.pan - D(10)) < D(0.1) and abs(m.tilt - D(5)) < D(0.1))
    pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(-5), duration=0.3))
    ok_state(ros, timeout=5.0, predicate=lambda m: m.pan < D(9.5))
    st = read_status(status)
    # The camera lists no relative space: the driver knows at connect and never tries RelativeMove.
    assert st['requests'].get('RelativeMove', 0) == 0 and st['requests']['AbsoluteMove'] >= 1
    assert st['faults'] >= 2           # GetNode, the first spaced request, the timeout


def test_a_camera_without_absolute_moves_is_positioned_by_timed_continuous_moves(ros, rig):
    """Issue 23 item 3: capability probing. The emulated camera implements neither AbsoluteMove
    nor RelativeMove and lists none of their spaces; the driver finds that at connect and runs
    absolute and relative commands as ContinuousMoves towards the target (each with a Timeout no
    longer than the time to arrive) and a Stop, inside the limits."""
    start_camera, start_driver, status = rig
    _, port = start_camera('--unsupported', 'AbsoluteMove,RelativeMove')
    driver = start_driver(port)
    ok_state(ros)
    assert driver.wait_for_log('absolute and relative commands run as continuous moves', 10.0), driver.log()
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    t0 = time.monotonic()
    pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(10.0), tilt=D(5.0), zoom=3.0))
    ok_state(ros, timeout=15.0, predicate=lambda m: not m.moving and abs(m.pan - D(10)) < D(0.5))
    took = time.monotonic() - t0
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    err = (abs(pan_deg(st) - 10.0), abs(tilt_deg(st) - 5.0))
    assert max(err) < 0.5, st
    pub.publish(cmd(PtzCommand.MODE_RELATIVE, pan=D(-4.0), tilt=D(2.0)))
    ok_state(ros, timeout=15.0, predicate=lambda m: not m.moving and abs(m.pan - D(6)) < D(0.5))
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    assert pan_deg(st) == pytest.approx(6.0, abs=0.5) and tilt_deg(st) == pytest.approx(7.0, abs=0.5)
    pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(120.0), tilt=D(0.0)))   # past +30: clamped
    ok_state(ros, timeout=20.0, predicate=lambda m: not m.moving and m.pan > D(25))
    st = wait_status(status, lambda s: not s['moving'], 3.0)
    assert 25.0 < pan_deg(st) <= 30.0
    req = st['requests']
    assert req.get('AbsoluteMove', 0) == 0 and req.get('RelativeMove', 0) == 0
    assert req['ContinuousMove'] >= 3 and req['Stop'] >= 3
    print(f'continuous-only camera: +10/+5 deg reached in {took:.1f} s within {max(err):.2f} deg by '
          f'{req["ContinuousMove"]} ContinuousMoves and {req["Stop"]} Stops in all; a target past '
          f'the limit stopped at {pan_deg(st):.1f} deg (limit 30)')


def test_wrong_password_is_a_fault_without_the_password(ros, rig, tmp_path, monkeypatch):
    start_camera, start_driver, status = rig
    _, port = start_camera()
    monkeypatch.setenv('PTZ_ONVIF_CREDENTIALS', 'admin:Wrong-Guess-99')
    driver = start_driver(port)
    st = ros.wait_for_message(PtzState, '/cam0/ptz/state', 20.0,
                              predicate=lambda m: m.status == PtzState.STATUS_FAULT and 'uthori' in m.status_message)
    assert 'Wrong-Guess-99' not in st.status_message
    driver.stop()
    assert 'Wrong-Guess-99' not in driver.log() and PASSWORD not in driver.log()


def test_unreachable_camera_and_bad_parameters(ros, rig, launch):
    _, start_driver, _ = rig
    start_driver(9, request_timeout=0.5)         # nothing listens on port 9
    st = ros.wait_for_message(PtzState, '/cam0/ptz/state', 20.0,
                              predicate=lambda m: m.status == PtzState.STATUS_FAULT and 'unreachable' in m.status_message)
    assert 'Connection' in st.status_message or 'refused' in st.status_message
    bad = start_driver(9, name='bad', resend_interval=2.0)
    bad.popen.wait(timeout=20)
    assert bad.popen.returncode == 2 and 'resend_interval must be shorter than device_timeout' in bad.log()
    assert 'Traceback' not in bad.log()


def test_credentials_appear_in_no_output_of_an_onvif_run(ros, rig, launch, tmp_path, monkeypatch):
    """Issue 23 item 9: an ONVIF run with the right password (from the environment, debug
    logging), then one with a wrong one (from a file), recorded whole (every topic, /rosout and
    /diagnostics among them): neither password, nor its user:password or base64 form, is in any
    log (the process's own output and the ROS log files), the bag, the diagnostics, the node's
    parameters (all read back through its parameter services) or the fault messages."""
    import base64
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.srv import GetParameters, ListParameters
    wrong = 'Wrong-Fi1e-Secret-77'
    secrets = [s.encode() for s in (PASSWORD, wrong, f'admin:{PASSWORD}', f'admin:{wrong}')]
    secrets += [base64.b64encode(s) for s in secrets[2:]]
    monkeypatch.setenv('ROS_LOG_DIR', str(tmp_path / 'roslog'))
    start_camera, start_driver, status = rig
    camera, port = start_camera()
    bag = tmp_path / 'bag'
    recorder = launch.cmd([harness.executable('ptz_bag', 'record'), '-o', bag, '--all'], name='record')
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    driver = start_driver(port)
    ok_state(ros)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(5), duration=0.5))
    assert ros.spin_until(lambda: len(diags) >= 2, 10.0)
    names = ros.call(ListParameters, '/cam0/onvif_driver_node/list_parameters',
                     ListParameters.Request()).result.names
    values = ros.call(GetParameters, '/cam0/onvif_driver_node/get_parameters',
                      GetParameters.Request(names=names)).values
    assert 'credentials_env' in names and len(values) == len(names)
    params = repr(list(zip(names, values))).encode()
    assert driver.stop() == 0

    cred = tmp_path / 'wrong.cred'
    cred.write_text(f'admin:{wrong}\n')
    cred.chmod(0o600)
    driver2 = start_driver(port, name='driver2', credentials_file=str(cred))
    fault = ros.wait_for_message(PtzState, '/cam0/ptz/state', 20.0,
                                 predicate=lambda m: m.status == PtzState.STATUS_FAULT and 'uthori' in m.status_message)
    assert ros.spin_until(lambda: any('uthori' in s.message for d in diags for s in d.status), 5.0)
    driver2.stop()
    recorder.send_signal(2)
    assert recorder.popen.wait(timeout=20) == 0, recorder.log()

    outputs = {'driver output': driver.log().encode(), 'driver2 output': driver2.log().encode(),
               'recorder output': recorder.log().encode(), 'parameters': params,
               'fault message': fault.status_message.encode(),
               'diagnostics': repr([(s.name, s.message, [(v.key, v.value) for v in s.values])
                                    for d in diags for s in d.status]).encode()}
    files = [p for p in (tmp_path / 'roslog').rglob('*') if p.is_file()] + \
            [p for p in bag.rglob('*') if p.is_file()]
    assert any(p.suffix == '.mcap' for p in files) and any('roslog' in str(p) for p in files)
    outputs.update({str(p.relative_to(tmp_path)): p.read_bytes() for p in files})
    assert b'/rosout' in b''.join(v for k, v in outputs.items() if k.endswith('.mcap'))
    leaks = [(where, s.decode()) for where, data in outputs.items() for s in secrets if s in data]
    assert leaks == []
    total = sum(map(len, outputs.values()))
    print(f'credentials: 0 of {len(secrets)} secret forms in {len(outputs)} outputs '
          f'({total:,} bytes: 2 driver logs, {len(files)} ROS log and bag files, '
          f'{len(names)} parameters, {sum(len(d.status) for d in diags)} diagnostic statuses, the fault)')


def test_a_camera_that_hangs_faults_or_talks_garbage_is_reported_and_recovered(ros, rig, tmp_path):
    """Issue 23 item 3: the camera stops answering, then answers every request with a SOAP
    fault, then with bytes that are not XML (onvif_emulator --control), each for 4 s with good
    spells between: ptz/state leaves OK (FAULT while the link is down, STALE while readings
    fail) and /diagnostics says so; the driver reconnects with backoff, ptz/state is OK again
    with the camera's position, and the driver never dies."""
    import json as _json
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    control = tmp_path / 'control.json'

    def mode(m):
        tmp = tmp_path / 'control.tmp'
        tmp.write_text(_json.dumps({'mode': m}))
        tmp.replace(control)

    mode('ok')
    start_camera, start_driver, status = rig
    camera, port = start_camera('--control', control)
    driver = start_driver(port, request_timeout=0.5, reconnect_min=0.2, reconnect_max=1.0)
    ok_state(ros)
    states = ros.collect(PtzState, '/cam0/ptz/state')
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    figures = {}
    for m in ('silent', 'fault', 'garbage'):
        states.clear()
        diags.clear()
        mode(m)
        t0 = time.monotonic()
        assert ros.spin_until(lambda: any(s.status != PtzState.STATUS_OK for s in states), 10.0), m
        left_ok = time.monotonic() - t0
        assert ros.spin_until(lambda: any(st.level >= DiagnosticStatus.WARN for d in diags for st in d.status), 5.0), m
        ros.spin_until(lambda: False, max(0.0, t0 + 4.0 - time.monotonic()))
        bad = sorted({s.status for s in states if s.status != PtzState.STATUS_OK})
        message = next(s.status_message for s in reversed(states) if s.status != PtzState.STATUS_OK)
        assert driver.alive(), driver.log()[-2000:]
        mode('ok')
        t1 = time.monotonic()
        ok_state(ros, timeout=15.0)
        figures[m] = (left_ok, [('OK', 'STALE', 'FAULT')[b] for b in bad], time.monotonic() - t1, message)
    st = read_status(status)
    assert all(st['modes'].get(m, 0) > 0 for m in ('silent', 'fault', 'garbage')), st['modes']
    assert driver.alive() and driver.stop() == 0
    for m, (left, bad, back, message) in figures.items():
        print(f'ONVIF camera {m}: ptz/state {"/".join(bad)} {left:.2f} s after ("{message[:70]}"), '
              f'/diagnostics WARN or ERROR; OK again {back:.2f} s after the camera recovered')
    assert all(back < 10.0 for _, _, back, _ in figures.values())


def test_onvif_speed_measures_the_speed_at_velocity_1(rig, launch):
    """The calibration command for cameras whose generic speed space is not the default 10 deg/s:
    on the emulated camera (10 deg/s at velocity 1 on both axes) it measures about 0.1745 rad/s
    and prints the two parameter values, and the camera ends where it started."""
    import json as _json
    start_camera, _, status = rig
    _, port = start_camera()
    proc = launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_speed'), '--host', '127.0.0.1',
                       '--port', port, '--velocity', '0.5', '--seconds', '1.0'], name='onvif_speed')
    assert proc.popen.wait(timeout=60) == 0, proc.log()
    out = _json.loads(proc.log()[proc.log().index('{'):])
    pan, tilt = out['parameters']['pan_speed_at_1'], out['parameters']['tilt_speed_at_1']
    assert pan == pytest.approx(D(10.0), rel=0.1) and tilt == pytest.approx(D(10.0), rel=0.1)
    st = read_status(status)
    assert abs(pan_deg(st)) < 1.0 and abs(tilt_deg(st)) < 1.0
    print(f'onvif_speed on the emulator: pan_speed_at_1 {pan:.4f}, tilt_speed_at_1 {tilt:.4f} rad/s '
          f'(true {D(10.0):.4f})')
