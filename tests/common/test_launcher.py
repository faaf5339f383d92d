"""ptz_common.launcher, the supervision behind scripts/launch_*.sh, run as the launchers run it
(``python -m ptz_common.launcher ... < SPEC``) with shell commands for children: the spec,
respawns with backoff, the after-death command, the duration, the stop verdicts, a second
signal. tests/graph/test_launch_common.py drives it through launch_common.sh."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from ptz_common import supervisor
from ptz_common.launcher import read_spec


def spec(*records) -> bytes:
    out = []
    for kind, name, *cmd in records:
        out += [kind, name, str(len(cmd)), *cmd]
    return b''.join(w.encode() + b'\0' for w in out)


def run(tmp_path, records, *args, timeout=30.0, signal_after=None):
    log_dir = tmp_path / 'logs'
    log_dir.mkdir(exist_ok=True)
    (log_dir / 'pids').write_text('launcher 1\n')
    p = subprocess.Popen([sys.executable, '-m', 'ptz_common.launcher', '--name', 'fake',
                          '--log-dir', str(log_dir), *args], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, process_group=0)
    p.stdin.write(spec(*records))
    p.stdin.close()
    try:
        for delay in signal_after or ():
            time.sleep(delay)
            p.send_signal(signal.SIGINT)
        err = p.stderr.read().decode()
        p.wait(timeout)
    finally:
        supervisor.stop(p)
        supervisor.kill_recorded(log_dir / 'pids')
    return p.returncode, err.splitlines(), log_dir


def test_the_spec_reads_back_and_a_malformed_one_is_refused():
    children, on_death = read_spec(spec(('child', 'a', 'sleep', '1'), ('child', 'b', 'x y'),
                                        ('on_death', 'a', 'echo', 'bye')))
    assert [(c.name, c.cmd) for c in children] == [('a', ['sleep', '1']), ('b', ['x y'])]
    assert on_death == {'a': ['echo', 'bye']}
    for bad, text in [(spec(('child', 'a')), 'needs 0 arguments'),
                      (b'child\0a\0two\0', 'malformed'),
                      (spec(('child', 'a', 'x'), ('child', 'a', 'y')), 'two children with one name'),
                      (spec(('child', 'a', 'x'), ('on_death', 'b', 'y')), 'no child named b'),
                      (b'child\0a\0' + b'3\0x\0', 'needs 3 arguments')]:
        with pytest.raises(ValueError, match=text):
            read_spec(bad)


def test_a_malformed_spec_is_one_line_and_status_2(tmp_path):
    rc, err, _ = run(tmp_path, [('nonsense', 'a', 'x')])
    assert rc == 2 and len(err) == 1 and err[0].startswith('fake: malformed launcher spec'), err


def test_a_dying_child_is_respawned_with_backoff_then_stops_everything(tmp_path):
    flaky = 'echo "[ERROR] [1.0] [f]: boom"; echo "last words"; exit 3'
    rc, err, log_dir = run(tmp_path, [('child', 'steady', 'sleep', '100'), ('child', 'flaky', 'bash', '-c', flaky)],
                           '--respawn', '2', '--respawn-delay-ms', '50')
    assert rc == 1, err
    assert err.count('flaky: [ERROR] [1.0] [f]: boom') == 1, err     # its first ERROR, once
    assert 'fake: flaky exited with status 3; respawning in 0.050 s (1 of 2)' in err, err
    assert 'fake: flaky exited with status 3; respawning in 0.100 s (2 of 2)' in err, err
    assert err[-2] == 'flaky: last words', err
    assert err[-1].startswith('fake: flaky exited with status 3 (see ') and err[-1].endswith('stopping the others')
    starts = [n for n, _ in supervisor.recorded(log_dir / 'pids')]
    assert starts == ['launcher', 'steady', 'flaky', 'flaky', 'flaky'], starts
    assert (log_dir / 'flaky.log').read_text().count('last words') == 3      # appended


def test_the_after_death_command_runs_once_per_death_with_its_output_in_the_log(tmp_path):
    rc, err, log_dir = run(tmp_path, [('child', 'drv', 'bash', '-c', 'exit 4'),
                                      ('on_death', 'drv', 'bash', '-c', 'echo sent Stop')])
    assert rc == 1
    assert err[:2] == ["fake: drv died: running its after-death command",
                       "fake: drv's after-death command exited with status 0"], err
    assert (log_dir / 'drv.log').read_text() == 'sent Stop\n'


def test_a_duration_stops_cleanly_and_a_child_that_ignores_sigint_is_reported(tmp_path):
    rc, err, _ = run(tmp_path, [('child', 'a', 'sleep', '100')], '--duration', '0.5')
    assert (rc, err) == (0, ['fake: stopping (duration)', 'fake: every node stopped cleanly'])
    stubborn = "trap '' INT; while :; do sleep 0.05; done"
    rc, err, _ = run(tmp_path, [('child', 'a', 'sleep', '100'), ('child', 'b', 'bash', '-c', stubborn)],
                     '--duration', '0.5', '--stop-timeout', '0.5')
    assert rc == 1 and err[0] == 'fake: stopping (duration)', err
    assert err[1].startswith('fake: b did not stop within 0.5 s of SIGINT; stopped by SIGTERM'), err


def test_sigint_stops_and_a_second_one_kills_what_is_left(tmp_path):
    stubborn = "trap '' INT TERM; while :; do sleep 0.05; done"
    t0 = time.monotonic()
    rc, err, _ = run(tmp_path, [('child', 'b', 'bash', '-c', stubborn)], '--stop-timeout', '30',
                     signal_after=[1.0, 0.5])
    assert time.monotonic() - t0 < 5.0, err
    assert rc == 1 and err[0] == 'fake: stopping (SIGINT)', err
    assert 'stopped by SIGKILL' in err[1], err
