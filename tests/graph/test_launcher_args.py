"""The launchers' command lines: --help, and every bad argument refused with one clear line and
exit status 2 before any node starts; lea_pool's own arguments likewise."""
import subprocess

import pytest

import harness
from graph import launch_tools as lt


def run(script, *args, timeout=60):
    cmd = ['bash', str(lt.SCRIPTS / script), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=str(harness.ROOT),
                          stdin=subprocess.DEVNULL)


@pytest.mark.parametrize('script', ['launch_sim.sh', 'launch_lcu.sh', 'launch_gcu.sh'])
def test_help(script):
    res = run(script, '--help')
    assert res.returncode == 0, res.stderr
    assert f'scripts/{script}' in res.stdout and '--log-dir' in res.stdout and '--duration' in res.stdout
    assert 'Ctrl-C' in res.stdout
    assert 'set -e' not in res.stdout and 'usage()' not in res.stdout   # the comment block only


CASES = [
    ('launch_sim.sh', ['--policy', 'smart'], "--policy must be trained, rule, zoom_only, noop (got 'smart')"),
    ('launch_sim.sh', ['--seed', '-1'], "--seed must be an integer >= 0 (got '-1')"),
    ('launch_sim.sh', ['--duration', 'soon'], "--duration must be seconds >= 0 (got 'soon')"),
    ('launch_sim.sh', ['--lea-params', '/nonexistent/lea.yaml'], "--lea-params: '/nonexistent/lea.yaml' is not a readable file"),
    ('launch_sim.sh', ['--sim-params'], '--sim-params needs a value'),
    ('launch_sim.sh', ['--pooled', 'yes'], "unknown argument 'yes'"),
    ('launch_sim.sh', ['--scenario', 'nowhere'], "'nowhere' is not a shipped scenario"),
    ('launch_lcu.sh', [], '--driver pelco|onvif|none is required'),
    ('launch_lcu.sh', ['--driver', 'visca'], "--driver must be pelco, onvif, none (got 'visca')"),
    ('launch_lcu.sh', ['--driver', 'pelco', '--camera', '0cam'], "--camera must be a ROS name"),
    ('launch_lcu.sh', ['--driver', 'pelco', '--driver-params', '/nonexistent.yaml'], "is not a readable file"),
    ('launch_lcu.sh', ['--driver', 'none', '--driver-params', 'pytest.ini'], 'no driver to give them to'),
    # No --lea-params: the LEA's sim detector would wait for a simulator that an LCU does not have.
    ('launch_lcu.sh', ['--driver', 'pelco', '--camera', 'cam4'],
     'without --lea-params the LEA would run the sim detector, which waits for a simulator on /cam4/sim/detections'),
    ('launch_lcu.sh', ['--driver', 'none'], 'or --sim-detections if a sim_node publishes them'),
    ('launch_gcu.sh', ['--cameras', 'cam0,cam0'], "--cameras: 'cam0' is listed twice"),
    ('launch_gcu.sh', ['--cameras', 'cam0,,cam1'], '--cameras must be a ROS name'),
    ('launch_gcu.sh', ['--weights', '/nonexistent.pt'], "--weights: '/nonexistent.pt' is not a readable file"),
    ('launch_gcu.sh', ['--verbose'], "unknown argument '--verbose'"),
]


@pytest.mark.parametrize('script,args,text', CASES, ids=[f'{s}:{" ".join(a)}' for s, a, _ in CASES])
def test_bad_arguments_are_one_line_and_exit_2(script, args, text, tmp_path):
    res = run(script, *args, '--log-dir', tmp_path / 'logs') if args[-1:] != ['--sim-params'] \
        else run(script, *args)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and text in lines[0], res.stderr
    assert lines[0].startswith(script.removesuffix('.sh') + ': ')
    assert lt.children(tmp_path / 'logs') == {}   # no node started


def test_lea_pool_refuses_bad_cameras_in_one_line(tmp_path):
    exe = str(harness.executable('ptz_lea_node', 'lea_pool'))
    cases = [([], 'the following arguments are required: CAM'),
             (['cam0', 'cam0'], 'camera ids repeat'),
             (['cam-0'], "camera id 'cam-0' is not a ROS name"),
             (['cam0', '--camera-params', 'cam1=x.yaml'], "'cam1' is not one of the cameras"),
             (['cam0', '--camera-params', f'cam0={tmp_path / "none.yaml"}'], 'is not a file'),
             (['cam0', '--camera-params', 'cam0'], 'takes CAM=FILE')]
    for args, text in cases:
        res = subprocess.run([exe, *args], capture_output=True, text=True, timeout=60,
                             stdin=subprocess.DEVNULL)
        assert res.returncode == 2, (args, res.stdout, res.stderr)
        lines = [line for line in res.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith('lea_pool: error:') and text in lines[0], \
            (args, res.stderr)
    res = subprocess.run([exe, '--help'], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and 'one executor' in res.stdout.lower(), res.stdout


def test_launch_common_is_sourced_not_run():
    text = (lt.SCRIPTS / 'launch_common.sh').read_text()
    assert 'launch_supervise' in text and not text.startswith('#!')
    for script in ('launch_sim.sh', 'launch_lcu.sh', 'launch_gcu.sh'):
        body = (lt.SCRIPTS / script).read_text()
        assert 'source "$(dirname "${BASH_SOURCE[0]}")/launch_common.sh"' in body
