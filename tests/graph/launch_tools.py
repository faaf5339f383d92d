"""Running the shell launchers (scripts/launch_*.sh) from tests: start one through the ``launch``
fixture, read the children it started from <log-dir>/pids, wait for it, and make sure that no
child outlives the test even when the launcher itself had to be killed; the installed example
parameter files, and editing their values as a user would."""
from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

from harness import INSTALL, ROOT

SCRIPTS = ROOT / 'scripts'
_launchers: dict[Path, object] = {}   # log dir -> the launcher process writing there


def start(launch, script: str, *args, log_dir: Path, name: str | None = None, prefix=()):
    """``scripts/<script> ARGS --log-dir LOG_DIR`` as a reaped test process; ``prefix`` goes
    before it (e.g. ``ip netns exec NS env ...``, a command that execs the rest)."""
    proc = launch.cmd([*map(str, prefix), 'bash', str(SCRIPTS / script), *map(str, args),
                       '--log-dir', str(log_dir)], name=name or script.removesuffix('.sh'))
    _launchers[Path(log_dir)] = proc
    return proc


def _pids(log_dir: Path) -> dict[str, int]:
    path = Path(log_dir) / 'pids'
    if not path.exists():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        name, pid = line.split()
        out[name] = int(pid)
    return out


def children(log_dir: Path) -> dict[str, int]:
    """{node name: pid} of every child the launcher started (its "pids" file)."""
    return {name: pid for name, pid in _pids(log_dir).items() if name != 'launcher'}


def launcher_pid(log_dir: Path) -> int | None:
    """The launcher's own pid, the "launcher" line of its "pids" file."""
    return _pids(log_dir).get('launcher')


def alive(pid: int) -> bool:
    """Running (a zombie, exited but not yet reaped by whoever adopted it, is not)."""
    from ptz_common import supervisor
    return supervisor.running(pid)


def wait_children(log_dir: Path, names, timeout: float) -> dict[str, int]:
    """Wait until the launcher has started every child in ``names``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = children(log_dir)
        if set(names) <= set(kids):
            return kids
        time.sleep(0.1)
    raise AssertionError(f'the launcher started {sorted(children(log_dir))}, not all of {sorted(names)}')


def wait_exit(proc, timeout: float) -> int:
    try:
        return proc.popen.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise AssertionError(f'{proc.name} still running {timeout} s later:\n{proc.log()[-3000:]}') from None


def left_running(log_dir: Path, timeout: float = 5.0) -> list[str]:
    """Children still running ``timeout`` s from now (a launcher must leave none)."""
    deadline = time.monotonic() + timeout
    while True:
        running = [n for n, pid in children(log_dir).items() if alive(pid)]
        if not running or time.monotonic() >= deadline:
            return running
        time.sleep(0.1)


def kill_leftovers(log_dir: Path) -> None:
    """Teardown: stop a launcher a failed test left running (``ptz_common.supervisor.stop``,
    SIGINT first, as Ctrl-C), then SIGKILL any child still running (each in its own process
    group)."""
    from ptz_common import supervisor
    proc = _launchers.pop(Path(log_dir), None)
    if proc is not None:
        proc.stop(timeout=40.0)
    supervisor.kill_recorded(Path(log_dir) / 'pids')


def node_log(log_dir: Path, name: str) -> str:
    try:
        return (Path(log_dir) / f'{name}.log').read_text(errors='replace')
    except FileNotFoundError:
        return ''


def all_logs(log_dir: Path, tail: int = 1500) -> str:
    return '\n'.join(f'----- {p.name} -----\n{p.read_text(errors="replace")[-tail:]}'
                     for p in sorted(Path(log_dir).glob('*.log')))


def example(package: str, name: str) -> Path:
    """An installed example parameter file: share/<package>/config/examples/<name>."""
    return INSTALL / package / 'share' / package / 'config' / 'examples' / name


def edit(text: str, **values) -> str:
    """``text`` with the value of each ``key: value  # comment`` line replaced, the comment kept
    (what a user does to an example file)."""
    for key, value in values.items():
        text, n = re.subn(rf'^(\s*{key}:\s*)[^#\n]*?(\s*#.*)?$',
                          lambda m: f'{m.group(1)}{value}{m.group(2) or ""}', text, flags=re.M)
        assert n == 1, f'{key}: {n} lines'
    return text
