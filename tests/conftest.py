"""Shared fixtures: every test gets its own ROS_DOMAIN_ID and localhost-only discovery;
processes started with ``launch`` are always reaped, and their logs are printed on failure."""
from __future__ import annotations

import os
import signal

import pytest

import harness


def pytest_configure(config):
    # A shell starts a background job (``scripts/test.sh &`` in a script) with SIGINT ignored,
    # and the processes the tests start would inherit that: nodes and launchers would then
    # ignore the SIGINT that stops them cleanly (bash cannot even trap it) and be killed
    # instead. Caught signals are reset on exec, ignored ones are not, so catch it here.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


# Tests that run a whole node graph, several processes with wall-clock bounds (rates, latencies,
# recovery times): two of them at once on a 2-core machine starve each other's nodes and miss
# those bounds. They share one xdist group, so scripts/test.sh runs them one after the other on
# one worker while the other worker runs everything else.
GRAPH_GROUP = ('reliability/', 'graph/', 'lea/test_lea_node_graph.py')
# ... but not these: shell-level launcher tests with plain commands for children, no node graph.
NOT_GRAPH = ('graph/test_launch_common.py', 'graph/test_launcher_args.py')


def pytest_collection_modifyitems(config, items):
    # Files with a slow test go first (keeping the order otherwise): the two xdist workers of
    # scripts/test.sh take whole files (or the graph group), and a long one left to the end
    # runs alone on one worker while the other idles.
    slow = {item.path for item in items if item.get_closest_marker('slow')}
    items.sort(key=lambda item: item.path not in slow)
    root = config.rootpath / 'tests'
    for item in items:
        rel = item.path.relative_to(root).as_posix() if item.path.is_relative_to(root) else str(item.path)
        # --dist loadgroup: one group per file (loadfile's unit, so module fixtures run once),
        # except the graph group.
        graph = rel.startswith(GRAPH_GROUP) and not rel.startswith(NOT_GRAPH)
        item.add_marker(pytest.mark.xdist_group('graph' if graph else rel))


@pytest.fixture
def ros_domain(monkeypatch):
    lease = harness.DomainLease()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(lease.domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    # Meant as "UDP only" (killed test processes leave Fast DDS shared-memory segments in
    # /dev/shm), but with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST rmw_fastrtps picks the
    # transports itself and shared memory stays on (README, known limits); it does apply to a
    # SUBNET test. The lea_node crashes at shutdown it was blamed for came from rclpy's signal
    # handling (ptz_common.ros.spin).
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    monkeypatch.setenv('PYTHONUNBUFFERED', '1')
    yield lease.domain_id
    lease.release()


@pytest.fixture
def ros(ros_domain):
    helper = harness.RosHelper(ros_domain)
    yield helper
    helper.close()


@pytest.fixture
def launch(ros_domain, tmp_path, request):
    """``launch(package, executable, params=..., namespace=..., remaps=..., name=...)`` starts an
    installed executable; ``launch.cmd([...], name=...)`` starts any command. All are stopped
    (SIGINT, then SIGTERM, then SIGKILL) at teardown."""
    procs: list[harness.Proc] = []

    def start_exe(package, exe, params=None, namespace=None, remaps=None, name=None,
                  node_name=None, args=()):
        cmd = [harness.executable(package, exe), *args,
               *harness.ros_args(params, namespace, remaps, node_name)]
        return start_cmd(cmd, name=name or f'{exe}{len(procs)}')

    def start_cmd(cmd, name):
        proc = harness.start(cmd, name, tmp_path, dict(os.environ))
        procs.append(proc)
        return proc

    start_exe.cmd = start_cmd
    start_exe.procs = procs
    yield start_exe
    for proc in reversed(procs):
        proc.stop()
    failed = getattr(request.node, 'rep_call', None)
    if failed is not None and failed.failed:
        for proc in procs:
            print(f'----- log of {proc.name} (exit {proc.popen.returncode}) -----\n{proc.log()[-4000:]}')


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, 'rep_' + rep.when, rep)
