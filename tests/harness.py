"""Test harness for PTZ-HRL: isolated ROS domains, installed executables as reaped subprocesses,
and waiting for topics with timeouts.

Everything here is used through the fixtures in ``conftest.py``::

    def test_something(ros, launch):
        proc = launch('ptz_sim_node', 'sim_node', params={'scenario': '...'})
        msg = ros.wait_for_message(PtzState, '/cam0/ptz/state', timeout=10.0)
"""
from __future__ import annotations

import fcntl
import itertools
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'

# Domain ids 1..100 keep clear of 0 (the default everybody else uses) and stay inside the
# range whose ports Fast DDS computes without overflow on Linux.
_domain_ids = itertools.cycle(random.Random(os.getpid()).sample(range(1, 101), 100))
LOCK_DIR = Path(os.environ.get('PTZ_DOMAIN_LOCK_DIR', '/tmp/ptz-hrl-domains'))


class DomainLease:
    """An exclusive ROS_DOMAIN_ID for one test, held with a file lock so that test runs in
    other processes on this machine (a second pytest, a developer's shell) never share it."""

    def __init__(self, attempts: int = 300):
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        for _ in range(attempts):
            domain = next(_domain_ids)
            fd = os.open(LOCK_DIR / f'{domain}.lock', os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            self.domain_id, self._fd = domain, fd
            return
        raise RuntimeError(f'no free ROS domain id in 1..100 after {attempts} tries ({LOCK_DIR})')

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing drops the lock
            self._fd = None


def executable(package: str, name: str) -> Path:
    path = INSTALL / package / 'lib' / package / name
    if not path.exists():
        raise FileNotFoundError(f'{path} is not installed; run scripts/bootstrap.sh')
    return path


def ros_args(params: dict | None = None, namespace: str | None = None,
             remaps: dict | None = None, node_name: str | None = None) -> list[str]:
    """Command-line ``--ros-args`` for parameters, namespace, remappings and node name."""
    args = ['--ros-args']
    for key, value in (params or {}).items():
        args += ['-p', f'{key}:={_param_text(value)}']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    if node_name:
        args += ['-r', f'__node:={node_name}']
    for src, dst in (remaps or {}).items():
        args += ['-r', f'{src}:={dst}']
    return args


def _param_text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_param_text(v) for v in value) + ']'
    if isinstance(value, str):
        return value if value else "''"
    return repr(value)


@dataclass
class Proc:
    """A started subprocess with its log file; ``stop()`` always reaps it."""
    name: str
    popen: subprocess.Popen
    log_path: Path

    def alive(self) -> bool:
        return self.popen.poll() is None

    def log(self) -> str:
        try:
            return self.log_path.read_text(errors='replace')
        except FileNotFoundError:
            return ''

    def wait_for_log(self, text: str, timeout: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.log():
                return True
            if not self.alive():
                return text in self.log()
            time.sleep(0.05)
        return False

    def send_signal(self, sig: int) -> None:
        if self.alive():
            os.killpg(self.popen.pid, sig)

    def kill(self) -> None:
        """SIGKILL the whole process group, as an unplugged machine would die."""
        self.send_signal(signal.SIGKILL)
        self.popen.wait(timeout=10)

    def stop(self, timeout: float = 5.0) -> int | None:
        """``ptz_common.supervisor.stop``: SIGINT (a Ctrl-C) with ``timeout`` s to exit, then
        SIGTERM, then SIGKILL, to the process group; returns the exit code (Popen's)."""
        from ptz_common import supervisor
        supervisor.stop(self.popen, supervisor.StopPolicy(interrupt_s=timeout))
        return self.popen.poll()


def start(cmd: list[str], name: str, log_dir: Path, env: dict) -> Proc:
    """``ptz_common.supervisor.spawn``: its own process group, output in LOG_DIR/NAME.log."""
    from ptz_common import supervisor
    log_path = log_dir / f'{name}.log'
    return Proc(name=name, popen=supervisor.spawn(cmd, log_path, env=env, cwd=str(ROOT)), log_path=log_path)


def python_tool(script: str) -> list[str]:
    """Command that runs ``tests/tools/<script>`` with the workspace's interpreter."""
    return [sys.executable, str(ROOT / 'tests' / 'tools' / script)]


class RosHelper:
    """An rclpy context and node of the test process, bound to the test's ROS domain."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f'pytest_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def spin_until(self, predicate, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return bool(predicate())

    def collect(self, msg_type, topic: str, qos=10) -> list:
        """Subscribe now; the returned list fills while the helper spins."""
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def wait_for_message(self, msg_type, topic: str, timeout: float = 10.0,
                         predicate=None, qos=10):
        """The first message on ``topic`` that satisfies ``predicate``; AssertionError on timeout."""
        got: list = []

        def on_msg(msg):
            if not got and (predicate is None or predicate(msg)):
                got.append(msg)
        sub = self.node.create_subscription(msg_type, topic, on_msg, qos)
        try:
            if not self.spin_until(lambda: bool(got), timeout):
                raise AssertionError(f'no matching {msg_type.__name__} on {topic} within {timeout} s')
            return got[0]
        finally:
            self.node.destroy_subscription(sub)

    def wait_for_subscribers(self, publisher, count: int = 1, timeout: float = 10.0) -> None:
        if not self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout):
            raise AssertionError(f'{publisher.topic_name}: no subscriber within {timeout} s')

    def call(self, srv_type, name: str, request, timeout: float = 10.0, idempotent: bool = False):
        """``idempotent``: a request unanswered after half the timeout is sent once more. Right
        after discovery Fast DDS can drop a first response: the server's response writer has
        not matched the new client's reader yet ("failed to send response (timeout)" in the
        server's log; seen once on a loaded machine). Only for requests that may run twice."""
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise AssertionError(f'service {name} not available within {timeout} s')
            future = client.call_async(request)
            if idempotent and not self.spin_until(future.done, timeout / 2):
                future = client.call_async(request)
            if not self.spin_until(future.done, timeout / 2 if idempotent else timeout):
                raise AssertionError(f'service {name} did not answer within {timeout} s')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)
