"""The shell launcher starts the real simulated graph (sim_node + one lea_node per camera) and
takes every child down with it when it is interrupted."""
import os
import signal
import subprocess
import time

import pytest

from harness import ROOT
from ptz_interfaces.msg import LeaStatus, SimMetrics


def group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


@pytest.mark.slow
@pytest.mark.xfail(raises=subprocess.TimeoutExpired, strict=False,
                   reason='known, unresolved: in full-suite runs from a fresh clone, lea_node '
                          'segfaults in librmw_fastrtps_shared_cpp at shutdown and the launcher '
                          'takes more than 30 s to exit after SIGINT (alone the test passes in '
                          '5 s); only that timeout is tolerated, every other check still fails')
def test_launcher_runs_graph_and_reaps_children(ros, launch, tmp_path):
    proc = launch.cmd(['bash', str(ROOT / 'scripts' / 'launch_sim_graph.sh'), '--scenario', 'demo',
                       '--policy', 'rule', '--log-dir', str(tmp_path / 'graph')], name='launcher')
    metrics = ros.wait_for_message(SimMetrics, '/sim/metrics', timeout=30.0)
    assert metrics.num_targets == 3
    seen = set()
    for cam in ('cam0', 'cam1', 'cam2'):
        status = ros.wait_for_message(LeaStatus, f'/{cam}/lea/status', timeout=30.0)
        seen.add(status.camera_id)
    assert seen == {'cam0', 'cam1', 'cam2'}

    # Interrupt only the launcher itself; its trap must stop sim_node and the LEAs.
    os.kill(proc.popen.pid, signal.SIGINT)
    proc.popen.wait(timeout=30)   # generous: on a loaded machine nodes take seconds to shut down
    deadline = time.monotonic() + 10.0
    while group_alive(proc.popen.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not group_alive(proc.popen.pid), 'launcher left child processes running'


def test_launcher_rejects_bad_arguments(launch):
    proc = launch.cmd(['bash', str(ROOT / 'scripts' / 'launch_sim_graph.sh'), '--policy', 'smart'],
                      name='bad_policy')
    assert proc.popen.wait(timeout=10) == 2
    assert '--policy must be trained, rule or noop' in proc.log()
    proc = launch.cmd(['bash', str(ROOT / 'scripts' / 'launch_sim_graph.sh'), '--scenario', 'nowhere'],
                      name='bad_scenario')
    assert proc.popen.wait(timeout=30) != 0
    assert "'nowhere' is not a shipped scenario" in proc.log()
