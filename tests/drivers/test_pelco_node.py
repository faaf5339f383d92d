"""pelco_driver_node against the pelco_emulator executable on a pseudo-terminal: commands over
topics move the emulated head, its position comes back on ptz/state, limits hold, a killed
commander leaves the head stopped within 1 s, shutdown stops it, unplug gives FAULT."""
import math
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from ptz_interfaces.msg import PtzCommand, PtzState
from sensor_msgs.msg import JointState

import harness
from drivers.driver_topics import cmd, last_refused
from drivers.emulator_status import read_status, wait_status

pytestmark = pytest.mark.slow

D = math.radians
TOOLS = Path(__file__).resolve().parent / 'tools'
CONFIG = harness.INSTALL / 'ptz_pelco_driver' / 'share' / 'ptz_pelco_driver' / 'config'
LIMITS = dict(pan_min=D(-20.0), pan_max=D(20.0), tilt_min=D(-10.0), tilt_max=D(15.0))


def head(path, address='1'):
    st = read_status(path)
    return None if st is None else st['heads'][address]


@pytest.fixture
def rig(launch, tmp_path):
    link, status = tmp_path / 'ttyPELCO', tmp_path / 'emu.json'

    def start_emulator(name='emulator', extra=()):
        proc = launch.cmd([harness.executable('ptz_pelco_driver', 'pelco_emulator'),
                           '--link', link, '--status', status, '--baud', '9600', *extra], name=name)
        assert proc.wait_for_log('pelco_emulator: heads', 10.0), proc.log()
        return proc

    def start_driver(namespace='/cam0', config=True, **params):
        # the installed, documented configuration first, then the test's overrides (rcl keeps
        # the file's type when an override changes it, so type errors are tested without it)
        p = dict(port=str(link), baudrate=9600, poll_rate=10.0, **LIMITS)
        p.update(params)
        args = ['--ros-args', '--params-file', CONFIG / 'pelco_driver_node.yaml'] if config else []
        return launch('ptz_pelco_driver', 'pelco_driver_node', params=p, namespace=namespace, args=args)

    return start_emulator, start_driver, status


def ok_state(ros, timeout=15.0, predicate=lambda m: True):
    return ros.wait_for_message(PtzState, '/cam0/ptz/state', timeout,
                                predicate=lambda m: m.status == PtzState.STATUS_OK and predicate(m))


def test_command_moves_head_and_position_comes_back(ros, rig):
    start_emulator, start_driver, status = rig
    start_emulator()
    start_driver()
    first = ok_state(ros)
    assert first.camera_id == 'cam0' and first.header.frame_id == 'cam0_base'
    assert first.pan_max == pytest.approx(D(20)) and first.zoom == pytest.approx(1.0)
    assert first.hfov == pytest.approx(D(60), rel=1e-3)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:            # a commander re-sending at 10 Hz
        pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(8), tilt_rate=D(-3), duration=0.3))
        ros.spin_for(0.1)
    pub.publish(cmd(PtzCommand.MODE_STOP))
    h = wait_status(status, lambda st: not st['heads']['1']['moving'], 3.0)['heads']['1']
    assert h['pan_deg'] == pytest.approx(-8.0, abs=1.5)     # + pan is counter-clockwise: "left"
    assert h['tilt_deg'] == pytest.approx(-3.0, abs=0.8)
    st = ok_state(ros, predicate=lambda m: abs(m.pan - D(-h['pan_deg'])) < D(0.05) and not m.moving)
    assert st.tilt == pytest.approx(D(h['tilt_deg']), abs=D(0.05))
    js = ros.wait_for_message(JointState, '/cam0/joint_states', 5.0)
    assert list(js.name) == ['cam0_pan', 'cam0_tilt'] and js.position[0] == pytest.approx(st.pan, abs=D(0.05))


def test_limits_hold_for_absolute_and_velocity_commands(ros, rig):
    start_emulator, start_driver, status = rig
    start_emulator()
    start_driver(zoom_max=5.0)
    ok_state(ros)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(90.0), tilt=D(-60.0), zoom=50.0))
    st = ok_state(ros, timeout=10.0, predicate=lambda m: abs(m.pan - D(20)) < D(0.05)
                  and abs(m.tilt - D(-10)) < D(0.05) and not m.moving)
    assert st.zoom == pytest.approx(5.0, abs=0.05) and st.zoom_max == 5.0
    h = head(status)
    assert h['pan_deg'] == pytest.approx(-20.0, abs=0.01) and h['tilt_deg'] == pytest.approx(-10.0, abs=0.01)
    # now jog up (and further left, into the pan limit it sits at) at the maximum rate for 3 s:
    # tilt must stop at +15 deg, not at the head's own +35, and pan must not move at all
    worst = -math.inf
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        pub.publish(cmd(PtzCommand.MODE_VELOCITY, tilt_rate=1.0, pan_rate=1.0, duration=0.5))
        ros.spin_for(0.1)
        worst = max(worst, head(status)['tilt_deg'])
    h = wait_status(status, lambda s: not s['heads']['1']['moving'], 2.0)['heads']['1']
    assert 13.0 < h['tilt_deg'] <= 15.0 and max(worst, h['tilt_deg']) <= 15.0
    assert h['pan_deg'] == pytest.approx(-20.0, abs=0.01)   # REP 103 pan +20 deg is head -20
    # preset 256 is outside ptz_common's 1..255 (and Pelco-D's one data byte): refused with the
    # reason on /diagnostics, and no frame reaches the head
    ros.spin_for(0.3)       # the stop frames the last velocity commands earned have gone out
    executed = head(status)['commands']
    pub.publish(cmd(PtzCommand.MODE_PRESET_GOTO, preset=256))
    refused = last_refused(ros, lambda v: 'preset' in v)
    assert 'preset: must be an integer 1..255 in MODE_PRESET_GOTO (got 256)' in refused
    assert head(status)['commands'] == executed


@pytest.mark.parametrize('repeat_hz,duration', [(0.0, 30.0), (10.0, 0.3)],
                         ids=['one-long-command', 'repeated-short-commands'])
def test_killed_commander_leaves_the_head_stopped_within_1s(ros, rig, launch, repeat_hz, duration):
    start_emulator, start_driver, status = rig
    start_emulator()
    start_driver(command_timeout=0.5)
    ok_state(ros)
    commander = launch.cmd([sys.executable, TOOLS / 'commander.py', '/cam0/ptz/cmd', str(D(10)),
                            str(duration), str(repeat_hz)], name='commander')
    assert commander.wait_for_log('SENT', 15.0), commander.log()
    wait_status(status, lambda s: s['heads']['1']['moving'], 3.0)
    time.sleep(0.35)                 # moving for a while, mid-way between re-sends
    # Under load a 0.3 s command can lapse just before its re-send arrives: make sure the
    # head is moving at the moment of the kill, so the stop measured below is the deadman's.
    wait_status(status, lambda s: s['heads']['1']['moving'], 3.0)
    t_kill = time.monotonic()
    commander.kill()
    st = wait_status(status, lambda s: not s['heads']['1']['moving'] and s['time'] > t_kill, 3.0)
    stopped_after = st['time'] - t_kill
    print(f'head stopped {stopped_after:.3f} s after SIGKILL of the commander')
    assert stopped_after < 1.0
    time.sleep(0.5)
    assert not head(status)['moving']


def test_shutdown_sends_stop(ros, rig):
    start_emulator, start_driver, status = rig
    start_emulator()
    driver = start_driver(command_timeout=5.0)
    ok_state(ros)
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(-5), duration=20.0))
    wait_status(status, lambda s: s['heads']['1']['moving'], 3.0)
    t0 = time.monotonic()
    assert driver.stop() == 0, driver.log()
    st = wait_status(status, lambda s: not s['heads']['1']['moving'], 2.0)
    assert st['time'] - t0 < 1.0               # long before the 5 s command timeout
    assert 'stop sent to 1 head(s) on shutdown' in driver.log()


def test_unplugged_port_reports_fault_and_recovers(ros, rig):
    """Issue 23 item 3: the serial port vanishes (the emulator and its pty gone, like a pulled USB
    adapter) and comes back, three times: FAULT on ptz/state and ERROR on /diagnostics naming the
    port, reconnection with backoff once it is back, OK with the new head's position, and the
    driver process never dies."""
    start_emulator, start_driver, status = rig
    emulator = start_emulator()
    driver = start_driver(reconnect_min=0.1, reconnect_max=0.3)
    ok_state(ros)
    to_fault, to_ok = [], []
    for k in range(3):
        emulator.kill()                  # the pty vanishes like a pulled USB adapter
        gone = time.monotonic()
        fault = ros.wait_for_message(PtzState, '/cam0/ptz/state', 10.0,
                                     predicate=lambda m: m.status == PtzState.STATUS_FAULT)
        to_fault.append(time.monotonic() - gone)
        assert 'ttyPELCO' in fault.status_message
        diag = ros.wait_for_message(DiagnosticArray, '/diagnostics', 5.0, predicate=lambda m: any(
            st.level == DiagnosticStatus.ERROR and 'ttyPELCO' in st.message for st in m.status))
        assert diag.status
        ros.spin_for(1.0)                # a while unplugged: the driver keeps retrying
        assert driver.alive()
        pan = -5.0 - k
        emulator = start_emulator(name=f'emulator{k + 2}', extra=['--pan', str(pan)])
        back = time.monotonic()
        st = ok_state(ros, predicate=lambda m: abs(m.pan - D(-pan)) < D(0.05))
        to_ok.append(time.monotonic() - back)
        assert st.status_message == ''
        ros.wait_for_message(DiagnosticArray, '/diagnostics', 5.0, predicate=lambda m: any(
            st.level == DiagnosticStatus.OK for st in m.status))
    assert driver.alive() and max(to_ok) < 5.0
    print(f'Pelco-D port vanished 3 times: FAULT on ptz/state {min(to_fault):.2f}-{max(to_fault):.2f} s '
          f'after, ERROR on /diagnostics; back, OK with the new position {min(to_ok):.2f}-'
          f'{max(to_ok):.2f} s after the port reappeared (reconnect backoff 0.1-0.3 s); driver alive')


def test_a_head_hung_upside_down_is_right_with_its_sign_calibration_only(ros, rig):
    """Issue 23 item 3: per-camera sign calibration, on an emulated head hung upside down (it
    pans counter-clockwise and tilts down when its counters say right and up). With the upright
    defaults, a REP 103 command to pan +10 deg (left) and tilt +5 deg (up) makes it look right
    and down, and ptz/state says the opposite of where it looks; with pan_inverted: false and
    tilt_inverted: true it looks where it is told, velocity commands turn it the right way, and
    ptz/state reports where it really looks."""
    start_emulator, start_driver, status = rig
    emulator = start_emulator(extra=['--mount', 'inverted'])
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    world = lambda: (head(status)['world_pan_deg'], head(status)['world_tilt_deg'])   # noqa: E731

    def aim(driver):
        ok_state(ros)
        ros.wait_for_subscribers(pub)
        pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(10.0), tilt=D(5.0)))
        st = ok_state(ros, predicate=lambda m: abs(m.pan - D(10)) < D(0.2) and abs(m.tilt - D(5)) < D(0.2)
                      and not m.moving)
        return st, world()

    wrong = start_driver()                                     # the upright defaults
    st, looks = aim(wrong)
    assert looks == pytest.approx((-10.0, -5.0), abs=0.2)      # right and down: mirrored
    assert wrong.stop() == 0
    right = start_driver(pan_inverted=False, tilt_inverted=True)
    st, looks = aim(right)
    assert looks == pytest.approx((10.0, 5.0), abs=0.2)
    assert (math.degrees(st.pan), math.degrees(st.tilt)) == pytest.approx(looks, abs=0.2)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:                               # +pan rate: counter-clockwise
        pub.publish(cmd(PtzCommand.MODE_VELOCITY, pan_rate=D(5), tilt_rate=D(-3), duration=0.3))
        ros.spin_for(0.1)
    wait_status(status, lambda s: not s['heads']['1']['moving'], 3.0)
    pan, tilt = world()
    assert pan > 13.0 and tilt < 3.5
    st = ok_state(ros, predicate=lambda m: not m.moving)
    assert (math.degrees(st.pan), math.degrees(st.tilt)) == pytest.approx((pan, tilt), abs=0.3)
    assert right.stop() == 0 and emulator.alive()
    print(f'inverted head: upright calibration sent +10/+5 deg to {-10.0:+.1f}/{-5.0:+.1f} deg; '
          f'pan_inverted false, tilt_inverted true: +10/+5 deg, velocity to {pan:+.1f}/{tilt:+.1f} deg, '
          f'ptz/state within 0.3 deg of where it looks')


def test_unanswered_queries_give_stale(ros, rig):
    start_emulator, start_driver, status = rig
    start_emulator()
    start_driver(address=7, stale_timeout=0.5)        # nobody answers at address 7
    st = ros.wait_for_message(PtzState, '/cam0/ptz/state', 15.0,
                              predicate=lambda m: m.status == PtzState.STATUS_STALE)
    assert 'no pan/tilt/zoom reply within 0.50 s' in st.status_message


def test_bad_parameters_exit_with_a_clear_message(launch, rig):
    _, start_driver, _ = rig
    bad = start_driver(pan_min=1.0, pan_max=0.5)
    bad.popen.wait(timeout=15)
    assert bad.popen.returncode == 2
    assert 'pan_min (1.0) must be < pan_max (0.5)' in bad.log()
    assert 'Traceback' not in bad.log()
    bad = start_driver(config=False, baudrate='fast')
    bad.popen.wait(timeout=15)
    assert bad.popen.returncode == 2 and 'parameter baudrate: expected int' in bad.log()


def test_stop_and_exit_stops_every_head_of_the_bus_and_says_when_it_cannot(rig):
    """What launch_lcu.sh runs after the driver died: one Stop per head, exit 0; no port: exit 1
    with one ERROR line naming it."""
    start_emulator, start_driver, status = rig
    start_emulator(extra=['--address', '1', '--address', '2'])
    once = start_driver(namespace=None, heads=['cam0', 'cam1'], stop_and_exit=True, **{'cam1.address': 2})
    assert once.popen.wait(timeout=30) == 0, once.log()
    assert 'stop_and_exit: Stop sent to address(es) [1, 2]' in once.log()
    heads = read_status(status)['heads']
    assert heads['1']['commands'] >= 2 and heads['2']['commands'] >= 2, heads   # two Stops each
    missing = start_driver(stop_and_exit=True, port='/nonexistent/ttyUSB9')
    assert missing.popen.wait(timeout=30) == 1, missing.log()
    assert 'stop_and_exit: no Stop reached /nonexistent/ttyUSB9' in missing.log()
    assert 'Traceback' not in missing.log()


def test_two_heads_share_one_noisy_echoing_bus(ros, rig):
    start_emulator, start_driver, status = rig
    start_emulator(extra=['--address', '1', '--address', '2', '--echo', '--noise', '0.1'])
    # one process owns the port: it runs in the root namespace and serves /cam0 and /cam1
    start_driver(namespace=None, heads=['cam0', 'cam1'], **{'cam1.address': 2, 'cam1.pan_max': D(5.0)})
    ros.wait_for_message(PtzState, '/cam1/ptz/state', 15.0,
                         predicate=lambda m: m.status == PtzState.STATUS_OK and m.camera_id == 'cam1')
    ok_state(ros)
    pub = ros.node.create_publisher(PtzCommand, '/cam1/ptz/cmd', 10)
    ros.wait_for_subscribers(pub)
    pub.publish(cmd(PtzCommand.MODE_ABSOLUTE, pan=D(30.0), tilt=D(2.0)))   # cam1 only, pan_max 5 deg
    st = ros.wait_for_message(PtzState, '/cam1/ptz/state', 10.0,
                              predicate=lambda m: abs(m.pan - D(5)) < D(0.05) and not m.moving)
    assert st.pan_max == pytest.approx(D(5.0))
    heads = read_status(status)['heads']
    assert heads['2']['pan_deg'] == pytest.approx(-5.0, abs=0.01) and heads['2']['tilt_deg'] == pytest.approx(2.0)
    assert heads['1']['pan_deg'] == 0.0 and heads['1']['commands'] <= 2      # only start-up stops
    cam0 = ok_state(ros)
    assert cam0.pan == pytest.approx(0.0) and cam0.pan_max == pytest.approx(D(20.0))
