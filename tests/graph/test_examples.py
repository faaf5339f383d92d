"""The example parameter files (config/examples/ of the driver, LEA and GPA packages), installed
and commented line by line, set only parameters their node declares, in its types; and, edited as
a newcomer would (the port, the camera's address, the model), they bring up two LCUs through
scripts/launch_lcu.sh on the emulated Pelco-D and ONVIF heads. Without a GCU the LEA that sees
something enhances on its own and says `standalone`; the one without video says it is blind.
(The GCU example runs in test_launch_lcu.py's launch_gcu test.)"""
import math
import os
import re
import signal
import time

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from ptz_interfaces.msg import LeaStatus, PtzCommand, PtzState
from sensor_msgs.msg import Image

import harness
from drivers.emulator_status import read_status
from graph import launch_tools as lt
from graph.launch_tools import edit, example
from ptz_common.params import coerce
from ptz_gpa_node.node_config import GpaNodeConfig
from ptz_lea_node.config import LeaNodeConfig
from ptz_pelco_driver import onvif_driver_node, pelco_driver_node

def _driver_check(specs):
    declared = {s.name: s.default for s in specs}

    def check(params):
        unknown = sorted(set(params) - set(declared))
        assert not unknown, f'not parameters of the node: {unknown}'
        for name, value in params.items():
            coerce(name, value, declared[name])
    return check


EXAMPLES = {
    ('ptz_pelco_driver', 'lcu_pelco.yaml'): _driver_check(
        pelco_driver_node.BUS_SPECS + pelco_driver_node.NODE_SPECS + pelco_driver_node.HEAD_SPECS),
    ('ptz_pelco_driver', 'lcu_onvif.yaml'): _driver_check(
        onvif_driver_node.CONNECTION_SPECS + onvif_driver_node.NODE_SPECS + onvif_driver_node.HEAD_SPECS),
    ('ptz_lea_node', 'lea_onnx.yaml'): LeaNodeConfig.from_values,
    ('ptz_gpa_node', 'gcu.yaml'): GpaNodeConfig.from_values,
}


@pytest.mark.parametrize('package,name', sorted(EXAMPLES), ids=[n for _, n in sorted(EXAMPLES)])
def test_example_sets_declared_parameters_in_their_types_each_with_a_comment(package, name):
    path = example(package, name)
    assert (harness.ROOT / 'src' / package / 'config' / 'examples' / name).exists()
    text = path.read_text()
    params = yaml.safe_load(text)['/**']['ros__parameters']
    assert len(params) >= 4
    EXAMPLES[(package, name)](params)     # unknown names and wrong types raise
    for key in params:
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f'{key}:'))
        assert '#' in line, f'{name}: {key} has no comment'
    assert f'cp install/{package}/share/{package}/config/examples/{name}' in text


def grey_frame(node):
    msg = Image(height=360, width=640, encoding='rgb8', step=640 * 3,
                data=np.full(360 * 640 * 3, 128, np.uint8).tobytes())
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.header.frame_id = 'cam0_optical_frame'
    return msg


@pytest.mark.slow
def test_lcu_examples_drive_the_emulated_heads(ros, launch, tmp_path):
    from lea.tiny_onnx import gated_model
    # The heads: a Pelco-D emulator on a pseudo-terminal, an ONVIF emulator with a password.
    link, pelco_status = tmp_path / 'ttyPELCO', tmp_path / 'pelco.json'
    emu = launch.cmd([harness.executable('ptz_pelco_driver', 'pelco_emulator'), '--link', link,
                      '--status', pelco_status], name='pelco_emulator')
    cred = tmp_path / 'cam1.cred'
    cred.write_text('admin:Example-Pa55\n')
    cred.chmod(0o600)
    camera = launch.cmd([harness.executable('ptz_pelco_driver', 'onvif_emulator'), '--port', '0',
                         '--credentials-file', cred], name='onvif_emulator')
    assert emu.wait_for_log('pelco_emulator: heads', 15.0), emu.log()
    assert camera.wait_for_log('listening on', 15.0), camera.log()
    onvif_port = int(re.search(r'127\.0\.0\.1:(\d+)', camera.log()).group(1))

    # The examples, edited as the newcomer does.
    files = {}
    for name, values in [('lcu_pelco.yaml', {'port': link}),
                         ('lcu_onvif.yaml', {'host': '127.0.0.1', 'port': onvif_port,
                                             'credentials_file': cred})]:
        files[name] = tmp_path / name
        files[name].write_text(edit(example('ptz_pelco_driver', name).read_text(), **values))
    # A tiny model that sees one small person up and right of the centre, at 0.9 x the mean
    # brightness of the frame: the LEA turns the head towards it.
    person = np.zeros((1, 4 + 80, 1), np.float32)
    person[0, :5, 0] = (70.0, 22.0, 4.0, 6.0, 0.9)    # cx, cy, w, h (network px of 96x64), score
    model = gated_model(tmp_path / 'person.onnx', person, slice(4, None), 1)
    lea_yaml = tmp_path / 'lea.yaml'
    lea_yaml.write_text(edit(example('ptz_lea_node', 'lea_onnx.yaml').read_text(),
                             onnx_weights=model, onnx_input_size='[64, 96]'))
    quick = tmp_path / 'quick.yaml'     # a second file after the example, as the launcher allows
    quick.write_text('/**:\n  ros__parameters:\n    standalone_timeout: 1.0\n')

    status = ros.collect(LeaStatus, '/cam0/lea/status')
    cmds = ros.collect(PtzCommand, '/cam0/ptz/cmd')
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    dirs = {cam: tmp_path / f'lcu-{cam}' for cam in ('cam0', 'cam1')}
    lcus = {
        'cam0': lt.start(launch, 'launch_lcu.sh', '--driver', 'pelco', '--camera', 'cam0',
                         '--driver-params', files['lcu_pelco.yaml'], '--lea-params', lea_yaml,
                         '--lea-params', quick, log_dir=dirs['cam0'], name='lcu-cam0'),
        'cam1': lt.start(launch, 'launch_lcu.sh', '--driver', 'onvif', '--camera', 'cam1',
                         '--driver-params', files['lcu_onvif.yaml'], '--lea-params', lea_yaml,
                         log_dir=dirs['cam1'], name='lcu-cam1'),
    }
    try:
        def logs():
            return '\n'.join(lt.all_logs(d) + p.log() for p, d in zip(lcus.values(), dirs.values()))
        for cam in ('cam0', 'cam1'):
            st = ros.wait_for_message(PtzState, f'/{cam}/ptz/state', timeout=30.0,
                                      predicate=lambda m: m.status == PtzState.STATUS_OK)
            assert st.pan_max == pytest.approx(math.radians(170.0))   # the example's limits
        # cam0 gets video (grey frames: the person at about 0.45); nobody plans.
        pub = ros.node.create_publisher(Image, '/cam0/image_raw', 10)
        ros.wait_for_subscribers(pub, timeout=30.0)

        def lea_diag(cam):
            mine = [d.status[0] for d in diags if d.status and d.status[0].name == f'lea_node: {cam}']
            return mine[-1] if mine else None

        def feed(until, timeout):
            """Video at 5 Hz until ``until()`` holds."""
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline and not until():
                pub.publish(grey_frame(ros.node))
                ros.spin_for(0.2)
            return until()

        def enhancing():
            return any(s.message.startswith('[standalone]') and s.state == LeaStatus.STATE_ENHANCING
                       for s in status)
        assert feed(lambda: enhancing() and cmds, 40.0), \
            ([(s.state, s.message) for s in status[-3:]], logs())
        # The head turns on the LEA's commands: to the right, clockwise from above, which the
        # head counts positive (pan_inverted); and the diagnostics say standalone.
        head = lambda: (read_status(pelco_status) or {}).get('heads', {}).get('1', {})
        assert feed(lambda: head().get('pan_deg', 0.0) >= 0.5, 20.0), (head(), cmds[-3:], logs())
        assert feed(lambda: lea_diag('cam0') is not None
                    and '(standalone)' in lea_diag('cam0').message, 5.0), lea_diag('cam0')
        # cam1 has no video: its LEA says it is blind, and where it waits.
        assert ros.spin_until(lambda: lea_diag('cam1') is not None
                              and 'blind: nothing on /cam1/image_raw' in lea_diag('cam1').message, 20.0)

        for cam, proc in lcus.items():
            os.kill(proc.popen.pid, signal.SIGINT)
        for cam, proc in lcus.items():
            assert lt.wait_exit(proc, 40.0) == 0, proc.log()
            console = proc.log()
            assert 'every node stopped cleanly' in console
            # Nothing went wrong: no node's ERROR or FATAL line reached the console.
            assert not [ln for ln in console.splitlines() if not ln.startswith('launch_lcu: ')], console
    finally:
        for d in dirs.values():
            lt.kill_leftovers(d)
