"""scripts/launch_lcu.sh on the emulated Pelco-D head (pelco_emulator on a pseudo-terminal): the
driver and the LEA come up in /cam0 with the parameter files given (the shipped Pelco-D example
with its port changed), an assignment from a planner elsewhere turns the head through the whole
chain (LEA -> ptz/cmd -> driver -> Pelco-D frames -> head), and Ctrl-C stops the LEA and then
the driver, which stops the head; a wrong port shows on the launcher's console. launch_gcu.sh
runs the shipped GCU example."""
import math
import os
import signal
import time

import pytest
from ptz_interfaces.msg import Assignment, AssignmentArray, DetectionArray, LeaStatus, PtzState

import harness
from drivers.emulator_status import read_status, wait_status
from graph import launch_tools as lt
from graph.launch_tools import edit, example

pytestmark = pytest.mark.slow

BEARING = math.radians(70.0)   # world yaw of the assigned target; the head starts at pan 0,
                               # 60 deg wide: out of view, so the LEA slews there first


@pytest.fixture
def log_dir(tmp_path):
    d = tmp_path / 'lcu'
    yield d
    lt.kill_leftovers(d)


def _pelco_rig(launch, tmp_path):
    """An emulated Pelco-D head on a pseudo-terminal, and the shipped example's driver file with
    its port changed to it."""
    link, status_file = tmp_path / 'ttyPELCO', tmp_path / 'emu.json'
    emu = launch.cmd([harness.executable('ptz_pelco_driver', 'pelco_emulator'), '--link', link,
                      '--status', status_file, '--baud', '9600'], name='emulator')
    assert emu.wait_for_log('pelco_emulator: heads', 15.0), emu.log()
    driver_yaml = tmp_path / 'pelco.yaml'
    driver_yaml.write_text(edit(example('ptz_pelco_driver', 'lcu_pelco.yaml').read_text(),
                                port=link, baudrate=9600, poll_rate=10.0))
    return status_file, driver_yaml


def test_launch_lcu_drives_the_emulated_pelco_head(ros, launch, log_dir, tmp_path):
    status_file, driver_yaml = _pelco_rig(launch, tmp_path)
    lea_yaml = tmp_path / 'lea.yaml'
    lea_yaml.write_text('/**:\n  ros__parameters:\n    policy: rule\n    standalone: false\n')

    status = ros.collect(LeaStatus, '/cam0/lea/status')
    proc = lt.start(launch, 'launch_lcu.sh', '--driver', 'pelco', '--camera', 'cam0',
                    '--driver-params', driver_yaml, '--lea-params', lea_yaml, '--sim-detections',
                    log_dir=log_dir)
    kids = lt.wait_children(log_dir, ['pelco_driver_node', 'lea_node'], 20.0)
    st = ros.wait_for_message(PtzState, '/cam0/ptz/state', timeout=30.0,
                              predicate=lambda m: m.status == PtzState.STATUS_OK)
    assert st.camera_id == 'cam0' and abs(st.pan) < 0.05
    assert ros.spin_until(lambda: bool(status), 40.0), lt.all_logs(log_dir)

    # No camera here: empty sim-backend detection frames let the LEA decide (at 2 Hz, since
    # the LEA waits sync_timeout = 0.3 s for a frame's image before it takes the frame
    # without one); the assignment is what a GCU's gpa_node would send.
    frames = ros.node.create_publisher(DetectionArray, '/cam0/sim/detections', 10)
    plan = ros.node.create_publisher(AssignmentArray, '/gpa/assignments', 10)
    a = Assignment(camera_id='cam0', global_target_id=5, has_bearing=True, bearing=BEARING,
                   elevation=-0.03)
    decision = AssignmentArray(decision_step=1, target_ids=[5], assignments=[a])

    def slewed():
        head = (read_status(status_file) or {}).get('heads', {}).get('1', {})
        return head.get('pan_deg', 0.0) < -30.0   # REP 103 +pan is "left": the head reports -pan
    deadline = time.monotonic() + 40.0
    while time.monotonic() < deadline and not slewed():
        msg = DetectionArray(image_width=640, image_height=360)
        msg.header.stamp = ros.node.get_clock().now().to_msg()
        msg.header.frame_id = 'cam0_optical_frame'
        frames.publish(msg)
        plan.publish(decision)
        ros.spin_for(0.5)
    assert slewed(), (read_status(status_file), [(s.state, s.message) for s in status[-3:]],
                      lt.all_logs(log_dir))
    assert any(s.state == LeaStatus.STATE_SLEWING and s.global_target_id == 5 for s in status)

    # Ctrl-C: the LEA, then the driver, which stops the head on its way down.
    os.kill(proc.popen.pid, signal.SIGINT)
    assert lt.wait_exit(proc, 30.0) == 0, proc.log()
    assert 'every node stopped cleanly' in proc.log()
    assert lt.left_running(log_dir) == []
    wait_status(status_file, lambda s: not s['heads']['1']['moving'], 5.0)
    assert set(kids) == {'pelco_driver_node', 'lea_node'}


def _onvif_rig(launch, tmp_path, extra=()):
    """An emulated ONVIF camera that ignores ContinuousMove's Timeout, and a driver file for it."""
    import re
    status_file = tmp_path / 'camera.json'
    cam = launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_emulator'), '--port', '0',
                      '--status', status_file, '--ignore-timeout', *extra], name='camera')
    assert cam.wait_for_log('listening on', 15.0), cam.log()
    port = int(re.search(r'127\.0\.0\.1:(\d+)', cam.log()).group(1))
    driver_yaml = tmp_path / 'onvif.yaml'
    driver_yaml.write_text(f'/**:\n  ros__parameters:\n    host: 127.0.0.1\n    port: {port}\n'
                           f'    poll_rate: 10.0\n    credentials_env: ""\n')
    return status_file, driver_yaml, port


def _drive_then_kill(ros, kill_pid, moving, rate=math.radians(5.0)):
    """Velocity commands until ``moving()``, then SIGKILL ``kill_pid`` (the driver) mid-move."""
    from ptz_interfaces.msg import PtzCommand
    pub = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(pub, timeout=20.0)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not moving():
        pub.publish(PtzCommand(mode=PtzCommand.MODE_VELOCITY, pan_rate=rate, duration=5.0))
        ros.spin_for(0.1)
    assert moving()
    os.kill(kill_pid, signal.SIGKILL)
    return time.monotonic()


def _onvif_moving(status_file):
    return lambda: bool((read_status(status_file) or {}).get('moving'))


def _pelco_moving(status_file):
    return lambda: bool((read_status(status_file) or {}).get('heads', {}).get('1', {}).get('moving'))


def _kill_driver_under_launcher(ros, launch, log_dir, tmp_path, driver, driver_yaml, moving, stopped,
                                status_file):
    """launch_lcu.sh --driver DRIVER with a rule LEA; the driver SIGKILLed mid-move; returns (the
    launcher, which must have exited with 1, s from the kill until ``stopped(status)``, that
    status)."""
    lea_yaml = tmp_path / 'lea.yaml'
    lea_yaml.write_text('/**:\n  ros__parameters:\n    policy: rule\n    standalone: false\n')
    proc = lt.start(launch, 'launch_lcu.sh', '--driver', driver, '--camera', 'cam0',
                    '--driver-params', driver_yaml, '--lea-params', lea_yaml, '--sim-detections',
                    log_dir=log_dir)
    kids = lt.wait_children(log_dir, [f'{driver}_driver_node', 'lea_node'], 20.0)
    ros.wait_for_message(PtzState, '/cam0/ptz/state', 30.0, predicate=lambda m: m.status == PtzState.STATUS_OK)
    killed = _drive_then_kill(ros, kids[f'{driver}_driver_node'], moving)
    st = wait_status(status_file, stopped, 15.0)
    took = time.monotonic() - killed
    assert lt.wait_exit(proc, 30.0) == 1, proc.log()
    return proc, took, st


def test_a_pelco_head_is_stopped_when_its_driver_dies(ros, launch, log_dir, tmp_path):
    """A Pelco-D head goes on with its last move when its driver dies (the protocol has no
    deadman): without the launcher it still moves 3 s after the driver's SIGKILL; under
    launch_lcu.sh the launcher runs the driver once more with stop_and_exit:=true, which sends
    it a Stop."""
    status_file, driver_yaml = _pelco_rig(launch, tmp_path)
    moving = _pelco_moving(status_file)
    exe = harness.executable('ptz_pelco_driver', 'pelco_driver_node')
    bare = launch.cmd([exe, '--ros-args', '--params-file', driver_yaml, '-r', '__ns:=/cam0'], name='bare_driver')
    ros.wait_for_message(PtzState, '/cam0/ptz/state', 30.0, predicate=lambda m: m.status == PtzState.STATUS_OK)
    _drive_then_kill(ros, bare.popen.pid, moving)
    ros.spin_for(3.0)
    assert moving(), 'the head stopped by itself: not the case tested'
    stopper = launch.cmd([exe, '--ros-args', '--params-file', driver_yaml, '-r', '__ns:=/cam0',
                          '-p', 'stop_and_exit:=true'], name='stopper')
    assert stopper.popen.wait(timeout=30) == 0, stopper.log()
    wait_status(status_file, lambda s: not s['heads']['1']['moving'], 5.0)

    proc, stopped, _ = _kill_driver_under_launcher(ros, launch, log_dir, tmp_path, 'pelco', driver_yaml,
                                                   moving, lambda s: not s['heads']['1']['moving'], status_file)
    assert "pelco_driver_node's after-death command exited with status 0" in proc.log(), proc.log()
    assert 'stop_and_exit: Stop sent to address(es) [1]' in lt.node_log(log_dir, 'pelco_driver_node')
    assert lt.left_running(log_dir) == []
    print(f'Pelco-D head: still moving 3 s after its driver was SIGKILLed without the launcher; '
          f'under launch_lcu.sh stopped {stopped:.2f} s after the SIGKILL (the launcher\'s '
          f'stop_and_exit run)')


def test_a_camera_that_ignores_the_timeout_is_stopped_when_its_driver_dies(ros, launch, log_dir, tmp_path):
    """Issue 23 item 8: a camera that ignores ContinuousMove's Timeout (onvif_emulator
    --ignore-timeout) keeps moving when its driver is SIGKILLed mid-move; under launch_lcu.sh the
    launcher runs the driver once more with stop_and_exit:=true, which stops it."""
    # Without the launcher: the camera moves on after the driver is gone.
    status_file, driver_yaml, _ = _onvif_rig(launch, tmp_path)
    bare = launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_driver_node'), '--ros-args',
                       '--params-file', driver_yaml, '-r', '__ns:=/cam0'], name='bare_driver')
    ros.wait_for_message(PtzState, '/cam0/ptz/state', 30.0, predicate=lambda m: m.status == PtzState.STATUS_OK)
    _drive_then_kill(ros, bare.popen.pid, _onvif_moving(status_file))
    ros.spin_for(3.0)
    assert read_status(status_file)['moving'], 'the camera stopped by itself: not the case tested'
    launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_driver_node'), '--ros-args',
                '--params-file', driver_yaml, '-r', '__ns:=/cam0', '-p', 'stop_and_exit:=true'],
               name='stopper').popen.wait(timeout=30)
    wait_status(status_file, lambda s: not s['moving'], 5.0)

    # Under the LCU launcher.
    proc, stopped, st = _kill_driver_under_launcher(ros, launch, log_dir, tmp_path, 'onvif', driver_yaml,
                                                    _onvif_moving(status_file), lambda s: not s['moving'],
                                                    status_file)
    log = proc.log()
    assert "onvif_driver_node's after-death command exited with status 0" in log, log
    assert 'stop_and_exit: Stop sent to' in lt.node_log(log_dir, 'onvif_driver_node')
    assert lt.left_running(log_dir) == []
    print(f'camera ignoring Timeout: still moving 3 s after its driver was SIGKILLed without the '
          f'launcher; under launch_lcu.sh stopped {stopped:.2f} s after the SIGKILL (the '
          f'launcher\'s stop_and_exit run), pan now {st["x"]:.3f} (generic)')


def test_launch_gcu_plans_for_the_cameras_given_and_stops_after_its_duration(launch, tmp_path):
    log_dir = tmp_path / 'gcu'
    try:
        t0 = time.monotonic()
        # The shipped example's camera_ids give way to --cameras, which comes after the files.
        proc = lt.start(launch, 'launch_gcu.sh', '--params', example('ptz_gpa_node', 'gcu.yaml'),
                        '--cameras', 'cam3,cam7', '--duration', '30', log_dir=log_dir)
        # gpa_node imports torch: beside another test worker on 2 cores it took over 20 s to
        # start once.
        deadline = time.monotonic() + 28.0
        while "gpa_node for ['cam3', 'cam7']" not in lt.node_log(log_dir, 'gpa_node'):
            assert time.monotonic() < deadline and proc.alive(), lt.all_logs(log_dir) + proc.log()
            time.sleep(0.2)
        assert lt.wait_exit(proc, 50.0) == 0, proc.log()
        assert time.monotonic() - t0 >= 30.0
        assert 'stopping (duration)' in proc.log() and 'every node stopped cleanly' in proc.log()
        assert not [ln for ln in proc.log().splitlines() if not ln.startswith('launch_gcu: ')], \
            proc.log()   # no ERROR or FATAL line of gpa_node's
        assert lt.left_running(log_dir) == []
    finally:
        lt.kill_leftovers(log_dir)


def test_a_wrong_serial_port_shows_on_the_launchers_console(launch, log_dir, tmp_path):
    """The driver's 'cannot open' ERROR line, only in its own log before, reaches the console
    once, prefixed with the node's name; the driver keeps retrying (FAULT), and Ctrl-C still
    stops everything cleanly."""
    driver_yaml = tmp_path / 'pelco.yaml'
    driver_yaml.write_text(f'/**:\n  ros__parameters:\n    port: {tmp_path / "ttyUSB9"}\n'
                           f'    reconnect_min: 0.1\n    reconnect_max: 0.2\n')
    proc = lt.start(launch, 'launch_lcu.sh', '--driver', 'pelco', '--driver-params', driver_yaml,
                    '--sim-detections', '--policy', 'noop', log_dir=log_dir)
    deadline = time.monotonic() + 40.0
    while not ('pelco_driver_node: [ERROR]' in proc.log()
               and 'lea_node for cam0' in lt.node_log(log_dir, 'lea_node')):
        assert time.monotonic() < deadline and proc.alive(), proc.log() + lt.all_logs(log_dir)
        time.sleep(0.2)
    assert lt.launcher_pid(log_dir) == proc.popen.pid
    # Ctrl-C from another shell: a SIGINT to the launcher's pid alone.
    os.kill(lt.launcher_pid(log_dir), signal.SIGINT)
    assert lt.wait_exit(proc, 30.0) == 0, proc.log()
    copied = [line for line in proc.log().splitlines() if line.startswith('pelco_driver_node: ')]
    assert len(copied) == 1 and 'cannot open' in copied[0] and str(tmp_path / 'ttyUSB9') in copied[0], \
        proc.log()
    assert '[cam0.pelco_driver_node]' in copied[0]
    assert lt.node_log(log_dir, 'pelco_driver_node').count('cannot open') >= 1
    assert 'every node stopped cleanly' in proc.log() and lt.left_running(log_dir) == []
