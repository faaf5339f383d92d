"""The bootstrap's pins resolve on both of its paths, and a failed install stops it loudly.

On a machine with /opt/ros/jazzy (Ubuntu 24.04) the venv keeps the system numpy, 1.26.4, so
every other pin must accept numpy 1.26 as well as the 2.x the wheel path installs. pip's own
resolver decides (a dry run against the package registry; nothing is installed)."""
import os
import shutil
import subprocess
import sys

import pytest

from harness import ROOT

UBUNTU_2404_NUMPY = '1.26.4'
pytestmark = pytest.mark.slow


def pip_args(tmp_path, numpy_version):
    out = subprocess.run(['bash', str(ROOT / 'scripts/pip_args.sh'), 'system', numpy_version,
                          str(tmp_path)], check=True, capture_output=True, text=True).stdout
    return out.split('\n')[:-1]


def _dry_run_cmd(args):
    return [sys.executable, '-m', 'pip', 'install', '--dry-run', '--ignore-installed',
            '--disable-pip-version-check', *args]


def _errors(p_out: str) -> str:
    return '\n'.join(l for l in p_out.splitlines() if not l.startswith('WARNING: Location'))


def dry_run(args, timeout=240):
    p = subprocess.run(_dry_run_cmd(args), capture_output=True, text=True, timeout=timeout)
    return p.returncode, _errors(p.stdout + p.stderr)


def py312_args(tmp_path):
    """Ubuntu 24.04's Python is 3.12: every pinned binary package has a cp312 wheel that accepts
    numpy 1.26. torch is left out (its PyPI build for 3.12 pulls CUDA wheels this registry
    mirror lacks, and it has no numpy requirement), as are pure-Python sdists (pip can only
    resolve wheels for a foreign interpreter; colcon needs the sdist-only EmPy)."""
    pip_args(tmp_path, UBUNTU_2404_NUMPY)
    reqs = (tmp_path / 'requirements-system-ros.txt').read_text().splitlines()
    skip = ('torch==', 'onvif-zeep==', 'pyserial==', 'colcon-common-extensions==')
    kept = [r for r in reqs if r.strip() and not r.startswith('#') and not r.startswith(skip)]
    assert any(r.startswith('opencv-python-headless==') for r in kept)
    (tmp_path / 'r312.txt').write_text('\n'.join(kept) + '\n')
    return ['--only-binary=:all:', '--python-version', '3.12',
            '--platform', 'manylinux_2_28_x86_64', '--platform', 'manylinux_2_17_x86_64',
            '--platform', 'manylinux2014_x86_64', '--platform', 'linux_x86_64',
            '--target', str(tmp_path / 'target'), '-r', str(tmp_path / 'r312.txt'),
            '-c', str(tmp_path / 'constraints-system-ros.txt')]


@pytest.fixture(scope='module')
def resolutions(tmp_path_factory):
    """Both resolver runs of the system-ROS pins, side by side (each waits mostly on the
    registry): {'numpy_1_26': (rc, errors), 'python_3_12': (rc, errors)}, and the folder
    pip_args wrote for the first."""
    sys_dir = tmp_path_factory.mktemp('system')
    args = {'numpy_1_26': pip_args(sys_dir, UBUNTU_2404_NUMPY),
            'python_3_12': py312_args(tmp_path_factory.mktemp('py312'))}
    procs = {k: subprocess.Popen(_dry_run_cmd(a), stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True) for k, a in args.items()}
    out = {}
    try:
        for k, p in procs.items():
            text, _ = p.communicate(timeout=240)
            out[k] = (p.returncode, _errors(text))
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    return out, sys_dir


def test_system_ros_pins_resolve_with_numpy_1_26(resolutions):
    out, sys_dir = resolutions
    assert (sys_dir / 'constraints-system-ros.txt').read_text().strip() == f'numpy=={UBUNTU_2404_NUMPY}'
    assert 'numpy==' not in (sys_dir / 'requirements-system-ros.txt').read_text()
    rc, err = out['numpy_1_26']
    assert rc == 0, f'the pins do not resolve against numpy {UBUNTU_2404_NUMPY}:\n{err}'


def test_system_ros_pins_resolve_for_python_3_12_wheels(resolutions):
    """See ``py312_args``."""
    rc, err = resolutions[0]['python_3_12']
    assert rc == 0, f'the pins do not resolve for Python 3.12 with numpy {UBUNTU_2404_NUMPY}:\n{err}'


def test_a_numpy_2_only_pin_is_caught(tmp_path):
    """The check can fail: a pin that needs numpy >= 2 does not resolve against 1.26."""
    pip_args(tmp_path, UBUNTU_2404_NUMPY)
    rc, err = dry_run(['opencv-python-headless==4.14.0.94', '-c',
                       str(tmp_path / 'constraints-system-ros.txt')])
    assert rc != 0 and 'numpy>=2' in err, err


def test_failed_pip_install_stops_the_bootstrap_with_pips_error(tmp_path):
    root = tmp_path / 'ws'
    shutil.copytree(ROOT / 'scripts', root / 'scripts')
    (root / 'src').mkdir()
    shutil.copy(ROOT / 'colcon.meta', root / 'colcon.meta')
    (root / 'scripts/requirements.txt').write_text('ptz-hrl-no-such-package==0.0.1\n')
    (root / 'scripts/requirements-ros-wheels.txt').write_text('')
    env = {k: v for k, v in os.environ.items() if not k.startswith(('VIRTUAL_ENV', 'PYTHONPATH'))}
    env['PTZ_USE_WHEELS'] = '1'
    p = subprocess.run(['bash', str(root / 'scripts/bootstrap.sh')], capture_output=True,
                       text=True, timeout=300, env=env)
    assert p.returncode != 0
    assert 'ptz-hrl-no-such-package' in p.stderr and 'ERROR' in p.stderr, p.stderr  # pip's own words
    assert 'error: pip install failed' in p.stderr
    assert 'colcon build' not in p.stderr                  # it stopped there
    assert not (root / '.venv/.ptz-stamp').exists()         # and the next run starts over
