"""onvif_driver_node against a camera we did not write: ipycam 1.3.0 (PyPI, pinned in
scripts/requirements-test-tools.txt), a virtual ONVIF camera, unmodified.

ipycam's PTZ replies use a ``ptz:`` prefix their envelope never declares; without the driver's
lenient reading (``onvif_xml``) every GetStatus failed and ptz/state stayed STALE. It also
ignores ContinuousMove's Timeout, so a driver killed mid-move left it moving: under
``launch_lcu.sh`` the launcher sends the Stop (``stop_and_exit``).

ipycam opens WS-Discovery (UDP 3702, multicast) besides its HTTP port, so everything here runs in
a network namespace of its own with only ``lo``: ipycam (``tools/ipycam_camera.py``, which writes
where its PTZ controller points to a status file), the driver or the LCU launcher, and
``tools/ptz_probe.py`` and ``tools/commander.py``, which publish and listen there (pytest's own
process cannot discover across namespaces). The namespace and everything in it is removed at the
end, also on failure."""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import pytest

import harness
from graph import launch_tools as lt
from graph.netns import PREFIX, _skip_without_netns, ip, remove_namespaces

pytestmark = pytest.mark.slow

TOOLS = Path(__file__).resolve().parent / 'tools'
IPYCAM_PATH = harness.ROOT / '.venv' / 'tools'
PORT = 18080
SECRET = 'admin:Ipy-Cam-Pa55'


@pytest.fixture
def ns(launch):
    name = f'{PREFIX}{os.getpid()}-ipycam'
    remove_namespaces([name])
    _skip_without_netns(f'{PREFIX}{os.getpid()}-')
    if not (IPYCAM_PATH / 'ipycam').is_dir():
        pytest.fail(f'ipycam is not installed in {IPYCAM_PATH} (scripts/bootstrap.sh installs it)')
    ip('netns', 'add', name)
    try:
        ip('-n', name, 'link', 'set', 'lo', 'up')
        yield name
    finally:
        for proc in reversed(launch.procs):
            proc.stop(timeout=10.0)
        remove_namespaces([name])


def in_ns(ns: str, *cmd, **env) -> list[str]:
    """``cmd`` inside ``ns``, DDS on its loopback only (UDP: no shared memory across namespaces)."""
    extra = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4',
             'PTZ_ONVIF_CREDENTIALS': SECRET, **env}
    return ['ip', 'netns', 'exec', ns, 'env', '--default-signal=INT,TERM',
            *(f'{k}={v}' for k, v in extra.items()), *map(str, cmd)]


def camera(launch, ns, tmp_path):
    status = tmp_path / 'ipycam.json'
    path = os.pathsep.join([str(IPYCAM_PATH), os.environ.get('PYTHONPATH', '')])
    proc = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'ipycam_camera.py', '--port', PORT,
                            '--credentials-env', 'IPY_CRED', '--status', status,
                            IPY_CRED=SECRET, PYTHONPATH=path), name='ipycam')
    assert proc.wait_for_log('ipycam_camera: listening', 30.0), proc.log()
    return status


def read(status: Path) -> dict:
    for _ in range(20):
        try:
            return json.loads(status.read_text())
        except (FileNotFoundError, ValueError):
            time.sleep(0.02)
    raise AssertionError(f'no status in {status}')


def wait(pred, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return bool(pred())


def states(probe) -> list[dict]:
    return [json.loads(line) for line in probe.log().splitlines() if line.startswith('{')]


def driver_cmd(ns, *params):
    return in_ns(ns, harness.executable('ptz_pelco_driver', 'onvif_driver_node'), '--ros-args',
                 '-p', 'host:=127.0.0.1', '-p', f'port:={PORT}', '-p', 'poll_rate:=10.0',
                 *params, '-r', '__ns:=/cam0')


def test_the_driver_works_against_the_unmodified_ipycam(launch, ns, tmp_path):
    status = camera(launch, ns, tmp_path)
    t0 = time.monotonic()
    driver = launch.cmd(driver_cmd(ns), name='driver')
    probe = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'ptz_probe.py', '/cam0/ptz/state'), name='probe')
    assert wait(lambda: any(s['status'] == 0 for s in states(probe)), 30.0), \
        (driver.log()[-2000:], probe.log()[-1000:])
    ok_after = time.monotonic() - t0
    assert driver.log().count('read through a lenient fallback') == 1
    assert 'GetStatus failed' not in driver.log()

    # Velocity: 0.1 rad/s for 1 s, re-sent at 10 Hz, then silence: the deadman's Stop.
    before = read(status)['pan']
    cmdr = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'commander.py', '/cam0/ptz/cmd', 0.1, 1.0, 10),
                      name='commander')
    assert cmdr.wait_for_log('SENT', 20.0), cmdr.log()
    assert wait(lambda: read(status)['vpan'] != 0.0, 5.0), driver.log()[-2000:]
    time.sleep(1.0)
    cmdr.stop(timeout=5.0)
    assert wait(lambda: read(status)['vpan'] == 0.0, 3.0), driver.log()[-2000:]
    moved = read(status)['pan'] - before
    assert moved != 0.0

    # Absolute: REP 103 pan 0.2 rad, tilt -0.1 rad.
    send = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'ptz_probe.py', '/cam0/ptz/state',
                            '--send', '/cam0/ptz/cmd', 'absolute', 0.2, -0.1, 2.0), name='sender')
    assert send.wait_for_log('probe: sent', 20.0), send.log()
    assert wait(lambda: any(s['status'] == 0 and abs(s['pan'] - 0.2) < 0.02 and abs(s['tilt'] + 0.1) < 0.02
                            for s in states(send)), 15.0), (states(send)[-3:], driver.log()[-1500:])
    last = states(send)[-1]
    send.stop(timeout=5.0)
    assert driver.stop() == 0 and 'Stop sent on shutdown' in driver.log()
    assert SECRET.split(':')[1] not in driver.log()

    # Its generic speed space is not the default 10 deg/s: measured by onvif_speed, then a
    # driver with the measured values turns 0.1 rad/s for 1 s into about 0.1 rad.
    speed = launch.cmd(in_ns(ns, harness.executable('ptz_pelco_driver', 'onvif_speed'), '--host',
                             '127.0.0.1', '--port', PORT, '--velocity', '0.05', '--seconds', '1.0'),
                       name='onvif_speed')
    assert speed.popen.wait(timeout=60) == 0, speed.log()
    cal = json.loads(speed.log()[speed.log().index('{'):])['parameters']
    assert cal['pan_speed_at_1'] > 5 * math.radians(10.0)        # the default is far off
    driver = launch.cmd(driver_cmd(ns, '-p', f'pan_speed_at_1:={cal["pan_speed_at_1"]}',
                                   '-p', f'tilt_speed_at_1:={cal["tilt_speed_at_1"]}',
                                   '-p', f'max_pan_rate:={math.radians(10.0)}'), name='driver2')
    assert driver.wait_for_log('read through a lenient fallback', 30.0), driver.log()
    time.sleep(1.0)
    before = read(status)['pan']
    # One command of 0.4 s (under the 0.5 s deadman), so the move lasts its duration.
    cmdr = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'commander.py', '/cam0/ptz/cmd', 0.1, 0.4, 0),
                      name='commander2')
    assert cmdr.wait_for_log('SENT', 20.0), cmdr.log()
    time.sleep(2.0)
    turned = abs(read(status)['pan'] - before) * math.pi       # generic x to rad (x = 1: 180 deg)
    cmdr.stop(timeout=5.0)
    assert turned == pytest.approx(0.04, rel=0.35), turned
    print(f'ipycam 1.3.0: ptz/state OK {ok_after:.1f} s after the driver started (lenient reading '
          f'logged once); with the default calibration 0.1 rad/s for 1 s moved its generic pan by '
          f'{moved:+.3f} ({abs(moved) * 180:.0f} deg); an absolute command reached pan '
          f'{last["pan"]:.3f} / tilt {last["tilt"]:.3f} rad (asked 0.200 / -0.100); onvif_speed '
          f'measured pan_speed_at_1 {cal["pan_speed_at_1"]:.3f}, tilt_speed_at_1 '
          f'{cal["tilt_speed_at_1"]:.3f} rad/s (default 0.175); with them 0.1 rad/s for 0.4 s turned '
          f'it {turned:.3f} rad (0.040 asked)')


def test_a_killed_driver_leaves_ipycam_moving_unless_the_lcu_launcher_stops_it(launch, ns, tmp_path):
    status = camera(launch, ns, tmp_path)

    def drive_and_kill(pid_of, rate):
        # Slowly: ipycam's generic speed is some 23 times the driver's default (see the other
        # test), and it must stay clear of its end stops while it moves on unattended.
        cmdr = launch.cmd(in_ns(ns, sys.executable, TOOLS / 'commander.py', '/cam0/ptz/cmd',
                                rate, 5.0, 10), name='commander')
        assert cmdr.wait_for_log('SENT', 30.0), cmdr.log()
        assert wait(lambda: read(status)['vpan'] != 0.0, 10.0)
        os.kill(pid_of(), signal.SIGKILL)
        killed = time.monotonic()
        cmdr.stop(timeout=5.0)
        return killed

    bare = launch.cmd(driver_cmd(ns), name='bare_driver')
    assert bare.wait_for_log('read through a lenient fallback', 30.0), bare.log()
    drive_and_kill(lambda: bare.popen.pid, 0.01)
    time.sleep(3.0)
    still = read(status)['vpan']
    assert still != 0.0, 'ipycam stopped by itself: not the case tested'
    stopper = launch.cmd(driver_cmd(ns, '-p', 'stop_and_exit:=true'), name='stopper')
    assert stopper.popen.wait(timeout=30) == 0, stopper.log()
    assert wait(lambda: read(status)['vpan'] == 0.0, 3.0)

    lea_yaml = tmp_path / 'lea.yaml'
    lea_yaml.write_text('/**:\n  ros__parameters:\n    policy: rule\n    standalone: false\n')
    driver_yaml = tmp_path / 'onvif.yaml'
    driver_yaml.write_text(f'/**:\n  ros__parameters:\n    host: 127.0.0.1\n    port: {PORT}\n    poll_rate: 10.0\n')
    log_dir = tmp_path / 'lcu'
    proc = lt.start(launch, 'launch_lcu.sh', '--driver', 'onvif', '--camera', 'cam0',
                    '--driver-params', driver_yaml, '--lea-params', lea_yaml, '--sim-detections',
                    log_dir=log_dir, prefix=in_ns(ns))
    lt.wait_children(log_dir, ['onvif_driver_node', 'lea_node'], 30.0)
    assert wait(lambda: 'lenient fallback' in lt.node_log(log_dir, 'onvif_driver_node'), 30.0)
    killed = drive_and_kill(lambda: lt.children(log_dir)['onvif_driver_node'], -0.01)
    assert wait(lambda: read(status)['vpan'] == 0.0, 15.0), lt.all_logs(log_dir)
    stopped = time.monotonic() - killed
    assert lt.wait_exit(proc, 30.0) == 1, proc.log()
    assert "onvif_driver_node's after-death command exited with status 0" in proc.log()
    assert lt.left_running(log_dir) == []
    print(f'ipycam ignores the Timeout: still moving 3 s after its bare driver was SIGKILLed '
          f'(generic pan velocity {still}); under launch_lcu.sh stopped {stopped:.2f} s after the SIGKILL')
