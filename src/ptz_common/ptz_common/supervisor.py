"""One way to start and stop the processes of the graph. The launchers (``launcher.py``, behind
scripts/launch_*.sh), ``graph_eval``, the benchmarks, the soak and the test harness all start
their children with ``spawn`` and stop them with ``stop``; ROS-free.

Starting: each child gets a process group of its own (its pgid is its pid), stdin from
/dev/null and its output in a log file. A Ctrl-C at the terminal then reaches only the process
that supervises, which passes exactly one SIGINT on to each child; a signal to the group reaches
whatever the child started itself.

Stopping, one order and one timeout policy (``StopPolicy``)::

    SIGINT  to the group, interrupt_s to exit   (Ctrl-C: nodes and launchers stop cleanly)
    SIGTERM to the group, terminate_s           (a process that ignores or hangs in SIGINT)
    SIGKILL to the group, kill_s                (nothing can ignore it)
    SIGKILL to the group once more              (anything the child left in it: no orphans)

``force()``, polled while waiting (a second Ctrl-C, say), jumps straight to SIGKILL. Exit
statuses are the shell's: 128 + N for a process killed by signal N, so 130 is "stopped by its
SIGINT".

A launcher killed by SIGKILL cannot stop its own children; they are named in its pids file
("NAME PID" per line). ``kill_recorded`` kills those still running, each only while its pid
still leads a process group of its own: a pid reused since by some other process does not."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

POLL_S = 0.05


@dataclass(frozen=True)
class StopPolicy:
    """How long each signal of the stop order gets before the next one is sent."""

    interrupt_s: float = 10.0
    """s after SIGINT (launchers: LAUNCH_STOP_TIMEOUT); a launcher stopping its nodes one at a
    time needs the sum of theirs."""
    terminate_s: float = 5.0
    """s after SIGTERM."""
    kill_s: float = 5.0
    """s after SIGKILL (only an unkillable process, stuck in the kernel, outlasts it)."""


@dataclass(frozen=True)
class Stopped:
    """What ``stop`` did."""

    status: int | None
    """Exit status, shell convention (128 + N: killed by signal N); None if it could not be
    reaped (it outlived even SIGKILL's wait)."""
    needed: str | None
    """'TERM' or 'KILL' when SIGINT was not enough; None when it was (or the process had exited
    already)."""


def shell_status(returncode: int | None) -> int | None:
    """Popen's returncode (-N: killed by signal N) as the shell reports it (128 + N)."""
    return None if returncode is None else (128 - returncode if returncode < 0 else returncode)


def describe(status: int) -> str:
    """'exited with status 2', 'was killed by SIGKILL (status 137)'."""
    if status > 128:
        try:
            name = signal.Signals(status - 128).name
        except ValueError:
            name = f'SIG{status - 128}'
        return f'was killed by {name} (status {status})'
    return f'exited with status {status}'


def spawn(cmd, log_path: Path, env: dict | None = None, cwd=None, append: bool = False) -> subprocess.Popen:
    """Start ``cmd`` in a process group of its own, stdin /dev/null, stdout and stderr into
    ``log_path`` (truncated, or appended to). SIGINT and SIGTERM start at their defaults (``env``
    execs the command, keeping the pid): a process started in the background of a
    non-interactive shell inherits an ignored SIGINT, and a bash launcher cannot trap a signal
    that was ignored at its start."""
    with open(log_path, 'ab' if append else 'wb') as log:
        return subprocess.Popen(['env', '--default-signal=INT,TERM', *map(str, cmd)],
                                stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                env=env, cwd=cwd, process_group=0)


def signal_group(pid: int, sig: int) -> bool:
    """``sig`` to the process group ``pid`` leads (to ``pid`` alone if it leads none); False if
    neither exists any more."""
    for send in (os.killpg, os.kill):
        try:
            send(pid, sig)
            return True
        except ProcessLookupError:
            continue
        except PermissionError:
            return False
    return False


def _wait(popen: subprocess.Popen, seconds: float, force: Callable[[], bool],
          tick: Callable[[], None] | None) -> bool:
    """True once ``popen`` has exited; False after ``seconds`` or when ``force()``."""
    deadline = time.monotonic() + seconds
    while popen.poll() is None:
        if force() or time.monotonic() >= deadline:
            return False
        if tick is not None:
            tick()
        time.sleep(POLL_S)
    return True


def stop(popen: subprocess.Popen, policy: StopPolicy = StopPolicy(),
         force: Callable[[], bool] = lambda: False, tick: Callable[[], None] | None = None) -> Stopped:
    """Stop ``popen`` and its process group in the order of the module docstring. ``tick`` is
    called while waiting (a launcher reads its children's logs meanwhile)."""
    needed = None
    if popen.poll() is None:
        for sig, seconds in ((signal.SIGINT, policy.interrupt_s), (signal.SIGTERM, policy.terminate_s),
                             (signal.SIGKILL, policy.kill_s)):
            if force() and sig != signal.SIGKILL:
                continue
            if sig != signal.SIGINT:
                needed = sig.name.removeprefix('SIG')
            signal_group(popen.pid, sig)
            if _wait(popen, seconds, force if sig != signal.SIGKILL else (lambda: False), tick):
                break
    try:
        os.killpg(popen.pid, signal.SIGKILL)     # whatever it left in its group
    except (ProcessLookupError, PermissionError):
        pass
    return Stopped(shell_status(popen.poll()), needed)


def running(pid: int) -> bool:
    """Running: neither gone nor a zombie (exited, not yet reaped by whoever adopted it)."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


def recorded(pids_file: Path) -> list[tuple[str, int]]:
    """(NAME, PID) per well-formed line of a launcher's pids file, the launcher's own line too."""
    out = []
    try:
        lines = Path(pids_file).read_text().splitlines()
    except OSError:
        return out
    for line in lines:
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            out.append((parts[0], int(parts[1])))
    return out


def kill_recorded(pids_file: Path, skip=('launcher',)) -> list[str]:
    """SIGKILL the process group of every process named in ``pids_file`` (but those in
    ``skip``) that still runs and still leads its own group; the names killed."""
    killed = []
    for name, pid in recorded(pids_file):
        if name in skip or not running(pid):
            continue
        try:
            if os.getpgid(pid) != pid:      # not the child we started: its pid was reused
                continue
            os.killpg(pid, signal.SIGKILL)
            killed.append(name)
        except (ProcessLookupError, PermissionError):
            pass
    return killed
