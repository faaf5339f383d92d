"""launch_common.sh's supervision loop: SIGTERM or SIGINT sent to a launcher's whole process
group (graph_eval.py sends SIGTERM, bench_graph.py and the tests' harness SIGINT) stops the
launcher and its children every time, wherever in its loop the signal lands. Its children are
plain `sleep`s, so only the shell code is under test, and the trials are many and fast."""
import os
import random
import signal
import subprocess
import time

import pytest

from graph import launch_tools as lt
from harness import ROOT

TRIALS = 10


@pytest.fixture
def launcher(tmp_path):
    script = tmp_path / 'fake_launch.sh'
    script.write_text(f"""LAUNCH_NAME=fake_launch
source {ROOT / 'scripts' / 'launch_common.sh'}
launch_init "$1"
launch_start a sleep 1000
launch_start b sleep 1000
launch_supervise 0
""")
    return script


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_a_signal_to_the_process_group_always_stops_the_launcher(launcher, tmp_path, sig):
    rng = random.Random(0)
    for trial in range(TRIALS):
        log_dir = tmp_path / f'logs{trial}'
        proc = subprocess.Popen(['bash', str(launcher), str(log_dir)], start_new_session=True,
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        try:
            lt.wait_children(log_dir, ['a', 'b'], 30.0)
            time.sleep(rng.uniform(0.0, 0.6))   # anywhere in the 0.2 s polling loop
            os.killpg(proc.pid, sig)
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            lt.kill_leftovers(log_dir)
            pytest.fail(f'trial {trial}: the launcher did not stop within 10 s of {sig.name}')
        assert f'fake_launch: stopping ({sig.name})' in out, out
        assert 'every node stopped cleanly' in out, out
        assert proc.returncode == 0, out
        assert lt.left_running(log_dir, timeout=0) == []
