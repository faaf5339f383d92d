"""Child processes and the ROS domain of scripts/bench_graph.py: a domain id leased as the test
harness leases its own, the benchmark's children started in their own sessions and stopped
(with a launcher's own children), and their CPU time."""
from __future__ import annotations

import fcntl
import os
import random
import subprocess
from pathlib import Path

from ptz_common import supervisor

ROOT = Path(__file__).resolve().parents[1]
LOCK_DIR = Path(os.environ.get('PTZ_DOMAIN_LOCK_DIR', '/tmp/ptz-hrl-domains'))   # tests/harness.py's
CLK_TCK = os.sysconf('SC_CLK_TCK')


class BenchError(RuntimeError):
    """A run that could not be measured; the message says which and where its logs are."""


# ---- ROS domain --------------------------------------------------------------------------------

def lease_domain(wanted: int | None):
    """An exclusive ROS_DOMAIN_ID, locked as the test harness locks its own (so a test run beside
    this one never shares it). Returns (domain id, open lock file)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = [wanted] if wanted is not None else random.sample(range(1, 101), 100)
    for d in ids:
        fd = os.open(LOCK_DIR / f'{d}.lock', os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return d, fd
        except BlockingIOError:
            os.close(fd)
    raise BenchError(f'ROS domain {wanted} is in use' if wanted is not None
                     else f'no free ROS domain id in 1..100 ({LOCK_DIR})')


# ---- child processes -----------------------------------------------------------------------------

class Children:
    """Processes this benchmark started (``ptz_common.supervisor``: each in its own process
    group, so a Ctrl-C at the terminal reaches the benchmark only), stopped one at a time in
    reverse order. A launcher's own children (its pids file) are killed too if they outlive it."""

    def __init__(self, log_dir: Path, env: dict):
        self.log_dir, self.env = log_dir, env
        self.procs: list[tuple[str, subprocess.Popen, Path | None]] = []

    def start(self, name: str, cmd: list[str], pids_file: Path | None = None) -> subprocess.Popen:
        p = supervisor.spawn(cmd, self.log_dir / f'{name}.log', env=self.env, cwd=ROOT)
        self.procs.append((name, p, pids_file))
        return p

    def dead(self) -> list[str]:
        return [f'{n} (status {p.returncode})' for n, p, _ in self.procs if p.poll() is not None]

    def pids(self) -> dict[str, int]:
        """{name: pid} of every node: a launcher's children from its pids file, others as started."""
        out = {}
        for name, p, pids_file in self.procs:
            if pids_file is None:
                out[name] = p.pid
            else:
                out.update((n, pid) for n, pid in supervisor.recorded(pids_file) if n != 'launcher')
        return out

    def stop(self, timeout: float = 20.0) -> dict[str, int | None]:
        """Stop every process; ``timeout`` s each after SIGINT (a launcher gets 3x: it stops its
        own nodes one at a time, up to LAUNCH_STOP_TIMEOUT s each)."""
        status = {}
        for name, p, pids_file in reversed(self.procs):
            supervisor.stop(p, supervisor.StopPolicy(interrupt_s=timeout * (3 if pids_file is not None else 1)))
            status[name] = p.returncode
            if pids_file is not None:
                supervisor.kill_recorded(pids_file)   # the launcher's leftovers
        self.procs = []
        return status


def cpu_seconds(pid: int) -> float | None:
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLK_TCK   # utime + stime
    except (OSError, IndexError, ValueError):
        return None
