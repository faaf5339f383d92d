"""ptz_common.supervisor, the one way the workspace stops a process: the signal order, the
timeouts, force, no orphans, and a killed launcher's children. The children are shell commands."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from ptz_common import supervisor
from ptz_common.supervisor import StopPolicy

FAST = StopPolicy(interrupt_s=1.0, terminate_s=1.0, kill_s=2.0)


def start(tmp_path, script: str, name: str = 'child') -> subprocess.Popen:
    p = supervisor.spawn(['bash', '-c', script], tmp_path / f'{name}.log')
    ready = tmp_path / f'{name}.log'
    deadline = time.monotonic() + 10.0
    while 'ready' not in ready.read_text() and time.monotonic() < deadline:   # traps are set
        time.sleep(0.02)
    return p


def test_spawn_gives_the_child_its_own_group_default_signals_and_a_log(tmp_path):
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)      # as a background job inherits it
    try:
        p = start(tmp_path, 'echo ready; grep SigIgn /proc/$$/status; exec sleep 100')
    finally:
        signal.signal(signal.SIGINT, old)
    assert os.getpgid(p.pid) == p.pid != os.getpgid(0)
    time.sleep(0.2)
    ignored = int((tmp_path / 'child.log').read_text().split('SigIgn:')[1].split()[0], 16)
    assert not ignored & (1 << (signal.SIGINT - 1)), 'SIGINT still ignored in the child'
    assert supervisor.stop(p, FAST) == supervisor.Stopped(130, None)


@pytest.mark.parametrize('traps, needed, status', [
    ('', None, 130),                                  # stops on its SIGINT
    ("trap 'exit 0' INT;", None, 0),
    ("trap '' INT;", 'TERM', 143),                    # ignores SIGINT
    ("trap '' INT TERM;", 'KILL', 137),               # ignores both
], ids=['int', 'int-clean', 'term', 'kill'])
def test_the_stop_order_is_int_then_term_then_kill(tmp_path, traps, needed, status):
    p = start(tmp_path, f'{traps} echo ready; while :; do sleep 0.05; done')
    t0 = time.monotonic()
    assert supervisor.stop(p, FAST) == supervisor.Stopped(status, needed)
    took = time.monotonic() - t0
    assert took < {None: 1.0, 'TERM': 2.0, 'KILL': 3.0}[needed] + 0.5, took


def test_force_goes_straight_to_sigkill(tmp_path):
    p = start(tmp_path, "trap '' INT TERM; echo ready; while :; do sleep 0.05; done")
    t0 = time.monotonic()
    assert supervisor.stop(p, StopPolicy(interrupt_s=30.0), force=lambda: True) == supervisor.Stopped(137, 'KILL')
    assert time.monotonic() - t0 < 1.0


def test_no_orphans_whatever_the_child_left_in_its_group_is_killed(tmp_path):
    # The child exits on SIGINT at once, leaving a grandchild that ignores SIGINT behind.
    pid_file = tmp_path / 'grandchild'
    p = start(tmp_path, f"(trap '' INT; exec sleep 100) & echo $! > {pid_file}; echo ready; wait")
    grandchild = int(pid_file.read_text())
    assert supervisor.running(grandchild)
    assert supervisor.stop(p, FAST).needed is None
    deadline = time.monotonic() + 2.0
    while supervisor.running(grandchild) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not supervisor.running(grandchild)


def test_kill_recorded_kills_a_dead_launchers_children_and_nothing_else(tmp_path):
    """A pids file as a SIGKILLed launcher leaves it: its own line, a running child, one that
    exited, and a pid that no longer leads its group (reused by some other process)."""
    alive = start(tmp_path, 'echo ready; exec sleep 100', name='alive')
    gone = start(tmp_path, 'echo ready', name='gone')
    gone.wait(5)
    member_file = tmp_path / 'member'
    leader = start(tmp_path, f'sleep 100 & echo $! > {member_file}; echo ready; wait', name='leader')
    member = int(member_file.read_text())          # in leader's group, leading none
    pids = tmp_path / 'pids'
    pids.write_text(f'launcher {os.getpid()}\nalive {alive.pid}\ngone {gone.pid}\nreused {member}\nbad line here\n')
    try:
        assert supervisor.recorded(pids)[:2] == [('launcher', os.getpid()), ('alive', alive.pid)]
        assert supervisor.kill_recorded(pids) == ['alive']
        alive.wait(5)
        assert alive.returncode == -signal.SIGKILL and supervisor.running(member)
        assert supervisor.kill_recorded(tmp_path / 'missing') == []
    finally:
        supervisor.stop(leader, FAST)


def test_exit_statuses_read_as_the_shell_reads_them():
    assert [supervisor.shell_status(rc) for rc in (0, 2, -2, -9, None)] == [0, 2, 130, 137, None]
    assert supervisor.describe(2) == 'exited with status 2'
    assert supervisor.describe(137) == 'was killed by SIGKILL (status 137)'
