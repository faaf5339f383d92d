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


def dry_run(args, timeout=240):
    cmd = [sys.executable, '-m', 'pip', 'install', '--dry-run', '--ignore-installed',
           '--disable-pip-version-check', *args]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    errors = '\n'.join(l for l in (p.stdout + p.stderr).splitlines()
                       if not l.startswith('WARNING: Location'))
    return p.returncode, errors


def test_system_ros_pins_resolve_with_numpy_1_26(tmp_path):
    args = pip_args(tmp_path, UBUNTU_2404_NUMPY)
    assert (tmp_path / 'constraints-system-ros.txt').read_text().strip() == f'numpy=={UBUNTU_2404_NUMPY}'
    assert 'numpy==' not in (tmp_path / 'requirements-system-ros.txt').read_text()
    rc, err = dry_run(args)
    assert rc == 0, f'the pins do not resolve against numpy {UBUNTU_2404_NUMPY}:\n{err}'


def test_system_ros_pins_resolve_for_python_3_12_wheels(tmp_path):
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
    rc, err = dry_run(['--only-binary=:all:', '--python-version', '3.12',
                       '--platform', 'manylinux_2_28_x86_64', '--platform', 'manylinux_2_17_x86_64',
                       '--platform', 'manylinux2014_x86_64', '--platform', 'linux_x86_64',
                       '--target', str(tmp_path / 'target'), '-r', str(tmp_path / 'r312.txt'),
                       '-c', str(tmp_path / 'constraints-system-ros.txt')])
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
