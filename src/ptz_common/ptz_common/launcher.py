"""The supervision of a shell launcher (scripts/launch_sim.sh, launch_lcu.sh, launch_gcu.sh):
scripts/launch_common.sh collects the children and then execs

    python3 -m ptz_common.launcher --name LAUNCHER --log-dir DIR [--duration S] [--respawn N]
        [--respawn-delay-ms MS] [--stop-timeout S] [--on-death-timeout S]  < SPEC

so this process keeps the launcher's pid. SPEC is NUL-separated records, one per child in
start order, ``child NAME ARGC ARG...`` and ``on_death NAME ARGC ARG...`` (printf '%s\\0'
needs no quoting). Children are started and stopped by ``supervisor`` (one stop order for the
whole workspace); this module adds what a launcher does with them:

- DIR/NAME.log gets each child's output; DIR/pids gets "NAME PID" per start (the launcher's own
  line, first, is written by launch_common.sh);
- the console (stderr) gets each child's first ERROR line and every FATAL line ("NAME: LINE"),
  and the last line of a child that died;
- a child that exits by itself: its on_death command runs once (at most --on-death-timeout s,
  output appended to its log); then it is started again if it has restarts left (--respawn N
  per child, backoff --respawn-delay-ms doubling per restart, at most 5 s), else everything
  stops;
- SIGINT or SIGTERM (or --duration over) stops every child, one at a time in reverse start
  order, with ``StopPolicy(interrupt_s=--stop-timeout)``: one at a time because Fast DDS 2.14 can
  hang a participant that is destroyed while it hears others go (DESIGN.md); a second signal
  SIGKILLs what is left.

Exit status: 0 when the run ended by signal or duration and every child exited cleanly after its
SIGINT (status 0 or 130); 1 when a child died by itself, or needed SIGTERM / SIGKILL, or crashed
on the way down."""
from __future__ import annotations

import argparse
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ptz_common import supervisor

LOOP_S = 0.2
MAX_BACKOFF_MS = 5000
LINES_PER_SCAN = 2000          # a flooding child cannot hold up the supervision
COLOUR = re.compile(r'^\x1b\[[^m]*m')


@dataclass
class Child:
    name: str
    cmd: list[str]
    log_path: Path
    on_death: list[str] | None = None
    popen: subprocess.Popen | None = None
    restarts: int = 0
    # The console's view of its log: read offset, the unfinished line, the last line, whether
    # its first ERROR was copied, and the line the console got last.
    offset: int = 0
    part: str = ''
    last: str = ''
    error_copied: bool = False
    echoed: str = ''
    stopped: supervisor.Stopped | None = field(default=None)


def read_spec(data: bytes) -> tuple[list[Child], dict[str, list[str]]]:
    """(children, {name: on_death command}) from SPEC; ValueError on a malformed one."""
    fields = data.split(b'\0')
    if fields and fields[-1] == b'':
        fields.pop()
    words = [f.decode('utf-8', 'surrogateescape') for f in fields]
    children, on_death, i = [], {}, 0
    while i < len(words):
        if i + 3 > len(words) or words[i] not in ('child', 'on_death') or not words[i + 2].isdigit():
            raise ValueError(f'malformed launcher spec at field {i}: {words[i:i + 3]}')
        kind, name, argc = words[i], words[i + 1], int(words[i + 2])
        args = words[i + 3:i + 3 + argc]
        if len(args) != argc or argc == 0:
            raise ValueError(f'malformed launcher spec: {kind} {name} needs {argc} arguments')
        if kind == 'child':
            children.append(Child(name, args, Path()))
        else:
            on_death[name] = args
        i += 3 + argc
    names = [c.name for c in children]
    if len(set(names)) != len(names):
        raise ValueError(f'two children with one name: {names}')
    for name in on_death:
        if name not in names:
            raise ValueError(f'on_death: no child named {name}')
    return children, on_death


class Launcher:
    def __init__(self, name: str, log_dir: Path, children: list[Child], respawn: int = 0,
                 respawn_delay_ms: int = 500, stop_timeout: float = 10.0, on_death_timeout: float = 10.0):
        self.name, self.log_dir, self.children = name, Path(log_dir), children
        self.respawn, self.respawn_delay_ms = respawn, respawn_delay_ms
        self.policy = supervisor.StopPolicy(interrupt_s=stop_timeout)
        self.on_death_timeout = on_death_timeout
        self.signal: str | None = None       # 'INT' / 'TERM' once asked to stop, 'FORCE' on a second
        for c in children:
            c.log_path = self.log_dir / f'{c.name}.log'

    # ---- console ------------------------------------------------------------------------------
    def say(self, text: str) -> None:
        print(f'{self.name}: {text}', file=sys.stderr, flush=True)

    def echo(self, c: Child, line: str) -> None:
        print(f'{c.name}: {line}', file=sys.stderr, flush=True)
        c.echoed = line

    def scan(self, final: bool = False) -> None:
        """Copy what the user must see from the children's logs (module docstring)."""
        for c in self.children:
            try:
                with open(c.log_path, 'rb') as f:
                    f.seek(c.offset)
                    data = f.read(1 << 20)
            except OSError:
                continue
            c.offset += len(data)
            lines = (c.part + data.decode('utf-8', 'replace')).split('\n')
            c.part = lines.pop()
            if len(lines) > LINES_PER_SCAN:
                lines = lines[-LINES_PER_SCAN:]
            for line in lines:
                self._line(c, line)
            if final and c.part:
                self._line(c, c.part)
                c.part = ''

    def _line(self, c: Child, line: str) -> None:
        line = line.rstrip('\r')
        if not line.strip():
            return
        c.last = line
        tag = COLOUR.sub('', line)
        if tag.startswith('[ERROR]') and not c.error_copied:
            c.error_copied = True
            self.echo(c, line)
        elif tag.startswith('[FATAL]'):
            self.echo(c, line)

    def show_last(self, c: Child) -> None:
        """A child that ended badly: its last log line too, unless the console just had it."""
        self.scan(final=True)
        if c.last and c.last != c.echoed:
            self.echo(c, c.last)

    # ---- children -----------------------------------------------------------------------------
    def spawn(self, c: Child, append: bool) -> None:
        c.popen = supervisor.spawn(c.cmd, c.log_path, append=append)
        with open(self.log_dir / 'pids', 'a') as f:
            f.write(f'{c.name} {c.popen.pid}\n')

    def after_death(self, c: Child) -> None:
        if c.on_death is None:
            return
        self.say(f'{c.name} died: running its after-death command')
        with open(c.log_path, 'ab') as log:
            try:
                status = subprocess.run(c.on_death, stdin=subprocess.DEVNULL, stdout=log,
                                        stderr=subprocess.STDOUT, timeout=self.on_death_timeout).returncode
                status = supervisor.shell_status(status)
            except subprocess.TimeoutExpired:
                status = 128 + signal.SIGKILL
            except OSError as exc:
                log.write(f'{self.name}: cannot run the after-death command: {exc}\n'.encode())
                status = 127
        self.say(f"{c.name}'s after-death command {supervisor.describe(status)}")

    def try_respawn(self, c: Child) -> bool:
        """Start ``c`` again after its backoff if it has restarts left."""
        if c.restarts >= self.respawn:
            return False
        ms = min(self.respawn_delay_ms << min(c.restarts, 10), MAX_BACKOFF_MS)
        self.show_last(c)
        self.say(f'{c.name} {supervisor.describe(self.status(c))}; respawning in {ms // 1000}.{ms % 1000:03d} s '
                 f'({c.restarts + 1} of {self.respawn})')
        deadline = time.monotonic() + ms / 1000.0
        while time.monotonic() < deadline:
            if self.signal:
                return True            # stopping anyway: supervise() sees it
            self.scan()
            time.sleep(supervisor.POLL_S)
        c.restarts += 1
        c.last = c.echoed = ''         # each death shows its own last line
        self.spawn(c, append=True)
        return True

    @staticmethod
    def status(c: Child) -> int:
        return supervisor.shell_status(c.popen.poll())

    # ---- the run ------------------------------------------------------------------------------
    def on_signal(self, signum, _frame) -> None:
        self.signal = 'FORCE' if self.signal else signal.Signals(signum).name.removeprefix('SIG')

    def supervise(self, duration: float = 0.0) -> int:
        for c in self.children:
            self.spawn(c, append=False)
        end = time.monotonic() + duration if duration > 0 else None
        why, died = None, None
        while why is None:
            if self.signal:
                why = f'SIG{self.signal}'
                break
            for c in self.children:
                if c.popen.poll() is not None:
                    self.after_death(c)
                    if not self.try_respawn(c):
                        why, died = 'died', c
                        break
            if why:
                break
            self.scan()
            if end is not None and time.monotonic() >= end:
                why = 'duration'
                break
            time.sleep(LOOP_S)
        rc = 0
        if died is not None:
            self.show_last(died)
            self.say(f'{died.name} {supervisor.describe(self.status(died))} (see {died.log_path}); '
                     f'stopping the others')
            rc = 1
        else:
            self.say(f'stopping ({why})')
        if not self.stop(died):
            rc = 1
        if rc == 0:
            self.say('every node stopped cleanly')
        return rc

    def stop(self, died: Child | None = None) -> bool:
        """Every child, reverse start order; True when each stopped cleanly on its SIGINT."""
        if self.signal is None:
            self.signal = 'STOP'       # a signal from now on is a second one
        for c in reversed(self.children):
            c.stopped = supervisor.stop(c.popen, self.policy, force=lambda: self.signal == 'FORCE',
                                        tick=self.scan)
        self.scan(final=True)
        clean = True
        for c in self.children:
            if c is died:
                continue               # reported already
            if c.stopped.needed:
                self.say(f'{c.name} did not stop within {self.policy.interrupt_s:g} s of SIGINT; stopped by '
                         f'SIG{c.stopped.needed} (see {c.log_path})')
                clean = False
            elif c.stopped.status not in (0, 130):
                self.show_last(c)
                self.say(f'{c.name} {supervisor.describe(c.stopped.status)} while stopping (see {c.log_path})')
                clean = False
        return clean


def _seconds(text: str) -> float:
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f'must be seconds >= 0, got {text!r}')
    return value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='ptz_common.launcher', description='A launcher\'s supervision (see the module docstring); the children come on stdin.')
    ap.add_argument('--name', required=True, help="the launcher's name, first word of its console lines")
    ap.add_argument('--log-dir', required=True, type=Path)
    ap.add_argument('--duration', type=_seconds, default=0.0, help='stop after S s (0: no limit)')
    ap.add_argument('--respawn', type=int, default=0, help='restarts per child (0: a death stops all)')
    ap.add_argument('--respawn-delay-ms', type=int, default=500, help='first backoff, doubling per restart')
    ap.add_argument('--stop-timeout', type=_seconds, default=10.0, help='s each child gets after its SIGINT')
    ap.add_argument('--on-death-timeout', type=_seconds, default=10.0, help='s an on_death command may run')
    args = ap.parse_args(argv)
    try:
        children, on_death = read_spec(sys.stdin.buffer.read())
    except ValueError as exc:
        print(f'{args.name}: {exc}', file=sys.stderr)
        return 2
    if not children:
        print(f'{args.name}: no children to start', file=sys.stderr)
        return 2
    for c in children:
        c.on_death = on_death.get(c.name)
    launcher = Launcher(args.name, args.log_dir, children, max(0, args.respawn),
                        max(0, args.respawn_delay_ms), args.stop_timeout, args.on_death_timeout)
    signal.signal(signal.SIGINT, launcher.on_signal)
    signal.signal(signal.SIGTERM, launcher.on_signal)
    try:
        return launcher.supervise(args.duration)
    finally:
        # Whatever ends this process (an exception included), no child outlives it.
        for c in children:
            if c.popen is not None and c.popen.poll() is None:
                supervisor.stop(c.popen, supervisor.StopPolicy(interrupt_s=5.0))


if __name__ == '__main__':
    sys.exit(main())
