"""launch_common.sh's supervision loop: SIGTERM or SIGINT sent to a launcher's whole process
group (graph_eval.py sends SIGTERM, bench_graph.py and the tests' harness SIGINT) stops the
launcher and its children every time, wherever in its loop the signal lands; what the children
log at ERROR and FATAL reaches the launcher's console. Its children are plain shell commands,
so only the shell code is under test, and the trials are many and fast."""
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


def test_the_console_gets_each_nodes_first_error_every_fatal_and_a_dead_nodes_last_line(tmp_path):
    """The children write ROS-format lines (one split across two writes, one colourised); the
    launcher's own pid heads "pids", and a SIGINT to it alone, as from another shell, stops all."""
    script = tmp_path / 'noisy_launch.sh'
    noisy = ('echo "[INFO] [1.0] [a]: up"; echo "[ERROR] [1.1] [a]: first error"; '
             'echo "[ERROR] [1.2] [a]: second error"; printf "[FATAL] [1.3] [a]: fat"; sleep 0.3; '
             'echo "al one"; printf "\\033[31m[FATAL] [1.4] [a]: fatal two\\033[0m\\n"; exec sleep 1000')
    dies = 'sleep 0.5; echo "[WARN] [2.0] [b]: warned"; echo "b: error: bad parameter"; exit 2'
    script.write_text(f"""LAUNCH_NAME=noisy_launch
source {ROOT / 'scripts' / 'launch_common.sh'}
launch_init "$1"
launch_start a bash -c '{noisy}'
launch_start quiet sleep 1000
launch_supervise 0
""")
    log_dir = tmp_path / 'logs'
    proc = subprocess.Popen(['bash', str(script), str(log_dir)], start_new_session=True,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        lt.wait_children(log_dir, ['a', 'quiet'], 30.0)
        assert lt.launcher_pid(log_dir) == proc.pid
        assert (log_dir / 'pids').read_text().splitlines()[0] == f'launcher {proc.pid}'
        deadline = time.monotonic() + 10.0
        while 'fatal two' not in (log_dir / 'a.log').read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)                      # a supervision round or two
        os.kill(proc.pid, signal.SIGINT)     # the launcher only, not its group
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        lt.kill_leftovers(log_dir)
    copied = [line for line in out.splitlines() if not line.startswith('noisy_launch: ')]
    assert copied == ['a: [ERROR] [1.1] [a]: first error',
                      'a: [FATAL] [1.3] [a]: fatal one',
                      'a: \x1b[31m[FATAL] [1.4] [a]: fatal two\x1b[0m'], out
    assert proc.returncode == 0 and 'every node stopped cleanly' in out, out
    assert lt.left_running(log_dir, timeout=0) == []

    # A node that dies: its last line comes before the launcher's verdict.
    script.write_text(script.read_text().replace("launch_start quiet sleep 1000",
                                                 f"launch_start b bash -c '{dies}'"))
    res = subprocess.run(['bash', str(script), str(tmp_path / 'logs2')], capture_output=True,
                         text=True, timeout=60, stdin=subprocess.DEVNULL, start_new_session=True)
    lines = res.stderr.splitlines()
    verdict = next(i for i, line in enumerate(lines) if 'b exited with status 2' in line)
    assert lines[verdict - 1] == 'b: b: error: bad parameter', res.stderr
    assert not any('warned' in line for line in lines) and res.returncode == 1, res.stderr
