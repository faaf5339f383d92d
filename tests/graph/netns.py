"""The test network of the multi-host graph tests (test_netns.py, reliability/test_link_faults.py):
every camera's local compute unit, the global compute unit and the simulated world each run in
a network namespace of their own, joined by a bridge; DDS discovers across that test network
only, and everything is torn down afterwards.

Topology of one run (``P`` = ``ptzhrl-<pytest pid>-``, so parallel runs never collide):

    Pworld  10.213.0.1  sim_node: the world, every camera's head and video
    Pcam0   10.213.0.2  scripts/launch_lcu.sh --driver none --sim-detections --camera cam0: cam0's lea_node
    Pcam1   10.213.0.3  the same for cam1
    Pcam2   10.213.0.4  the same for cam2
    Pgcu    10.213.0.5  scripts/launch_gcu.sh: gpa_node; and episode_observer.py, the test's
                        subscriber, which writes its verdict to a JSON file
       |  |  |  |  |    one veth pair per host: eth0 there, port v-<host> on the bridge
    Pbridge             br0, a Linux bridge with only those five ports (no address, no uplink)

Each host has ``lo`` (up) and ``eth0`` (10.213.0.x/24) and one route besides its subnet's:
224.0.0.0/4 on eth0. Fast DDS picks the interface of its discovery multicast (239.255.0.1)
itself and discovers without that route (tried here), but with no default route a multicast
sender that leaves the choice to the kernel gets "network unreachable". The bridge lives in its
own namespace and each veth pair is created there, so no interface or route ever enters the
host's (root) namespace, and nothing in the test network has a path to any other address.

DDS confinement: the processes in the namespaces run with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``
(not ``ROS_STATIC_PEERS``): that is what a real LCU/GCU network uses (README), it needs no
per-process list of peer addresses, and the only subnet these processes can reach is the test
bridge, so multicast discovery finds exactly the test's hosts. ``FASTDDS_BUILTIN_TRANSPORTS=
UDPv4`` turns Fast DDS's shared-memory transport off: all namespaces share this machine's
/dev/shm, and every byte must cross the bridge as it would between hosts (the test checks the
hosts' eth0 counters). Variables that would point discovery elsewhere (static peers, discovery
server, Fast DDS XML profiles) are removed. The test leases its ROS_DOMAIN_ID like every other
test (conftest.py), and the processes in the namespaces inherit it. The pytest process stays in
the root namespace with LOCALHOST discovery, so the episode is observed and checked by a
subprocess inside the test network (on the GCU host); pytest itself, on the same domain, must
see none of the graph's nodes (a graph process started outside the namespaces would show up
there: tried here).

Teardown, also when the test fails: the processes started are stopped in reverse start order
(GCU, LCUs, world, observer), SIGINT then SIGTERM then SIGKILL; any child of a killed launcher
is killed; whatever still runs in a namespace (``ip netns pids``) is killed; then every
namespace is deleted. The test itself stops the graph the normal way (one Ctrl-C per launcher)
and checks that no namespace of this run, no process in one and no new interface on the host is
left. Namespaces that a killed earlier run left behind (its pid gone) are removed first.
Skipped where network namespaces cannot be made (no ``ip``; without CAP_SYS_ADMIN and
CAP_NET_ADMIN; no bridge or veth support)."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import harness
from graph import launch_tools as lt

CAMS = ('cam0', 'cam1', 'cam2')
HOSTS = ('world', *CAMS, 'gcu')
SUBNET = '10.213.0'
PREFIX = 'ptzhrl-'          # every namespace of these tests: ptzhrl-<pytest pid>-<host>

# Inside the test network: discovery over the subnet, UDP only, and nothing inherited that
# would send discovery anywhere else.
DDS_ENV = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
DDS_UNSET = ('ROS_STATIC_PEERS', 'ROS_DISCOVERY_SERVER', 'ROS_LOCALHOST_ONLY',
             'FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def ip(*args, check=True) -> subprocess.CompletedProcess:
    res = subprocess.run(['ip', *args], capture_output=True, text=True, timeout=20,
                         stdin=subprocess.DEVNULL)
    if check and res.returncode != 0:
        raise RuntimeError(f'ip {" ".join(args)} failed: {(res.stderr or res.stdout).strip()}')
    return res


def netns_names() -> list[str]:
    return [line.split()[0] for line in ip('netns', 'list').stdout.splitlines() if line.strip()]


def netns_pids(ns: str) -> list[int]:
    res = ip('netns', 'pids', ns, check=False)
    return [int(p) for p in res.stdout.split()] if res.returncode == 0 else []


def root_links() -> set[str]:
    """Interface names of the namespace this test process runs in (the host's)."""
    return {line.split(':')[1].strip().split('@')[0] for line in ip('-o', 'link').stdout.splitlines()}


def remove_namespaces(names) -> None:
    """Kill every process in the namespaces (SIGTERM, then SIGKILL), then delete them."""
    names = [n for n in names if n in netns_names()]
    for sig, wait_s in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 5.0)):
        pids = [p for ns in names for p in netns_pids(ns)]
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, sig)
            except (ProcessLookupError, PermissionError):
                pass
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline and any(netns_pids(ns) for ns in names):
            time.sleep(0.1)
    for ns in names:
        ip('netns', 'del', ns, check=False)


class Network:
    """The test network: a bridge namespace and one namespace ("host") per entry of ``hosts``."""

    def __init__(self, prefix: str, hosts, subnet: str, impaired: dict | None = None):
        """``impaired``: {host: (delay_s, loss)}: that host's link is ``impaired_link.py``'s
        instead of a veth pair (everything it exchanges, except with the world host, delayed
        and dropped so, both ways)."""
        self.prefix = prefix
        self.impaired = dict(impaired or {})
        self.relays: dict[str, tuple[subprocess.Popen, object]] = {}   # host: (process, its log)
        self.bridge = f'{prefix}bridge'
        self.ns = {h: f'{prefix}{h}' for h in hosts}
        self.addr = {h: f'{subnet}.{i}' for i, h in enumerate(hosts, 1)}
        self.log_dirs = []          # the launchers' log dirs (their pids files)
        self.host_links = set()     # the root namespace's interfaces before build()

    def build(self) -> None:
        self.host_links = root_links()
        b = self.bridge
        ip('netns', 'add', b)
        # No IGMP querier on this network: with snooping off the bridge floods multicast (DDS
        # discovery) to every port, as a plain switch does.
        ip('-n', b, 'link', 'add', 'br0', 'type', 'bridge', 'mcast_snooping', '0')
        ip('-n', b, 'link', 'set', 'br0', 'up')
        for host, ns in self.ns.items():
            ip('netns', 'add', ns)
            port = f'v-{host}'   # interface names: at most 15 characters
            if host in self.impaired:
                self._impaired_link(host, port)
            else:
                # Made in the bridge namespace with its peer created straight in the host's:
                # neither end ever exists in the root namespace.
                ip('-n', b, 'link', 'add', port, 'type', 'veth', 'peer', 'name', 'eth0', 'netns', ns)
            ip('-n', b, 'link', 'set', port, 'master', 'br0', 'up')
            ip('-n', ns, 'link', 'set', 'lo', 'up')
            ip('-n', ns, 'addr', 'add', f'{self.addr[host]}/24', 'dev', 'eth0')
            ip('-n', ns, 'link', 'set', 'eth0', 'up')
            ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', 'eth0')   # multicast (docstring)

    def _impaired_link(self, host: str, port: str) -> None:
        """Both TAP devices are made by the relay in the bridge namespace; the inner one then
        moves to the host's and becomes its eth0."""
        delay_s, loss = self.impaired[host]
        inner = f'i-{host}'
        log = open(self.log_path(host), 'w+')
        proc = subprocess.Popen(
            ['ip', 'netns', 'exec', self.bridge, sys.executable, str(Path(__file__).with_name('impaired_link.py')),
             '--inner', inner, '--outer', port, '--delay', str(delay_s), '--loss', str(loss),
             '--exempt', self.addr['world'] if 'world' in self.addr else ''],
            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.relays[host] = (proc, log)
        deadline = time.monotonic() + 10.0
        while 'impaired_link: ready' not in self.relay_log(host):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'impaired_link for {host} did not start: {self.relay_log(host)}')
            time.sleep(0.05)
        ip('-n', self.bridge, 'link', 'set', inner, 'netns', self.ns[host])
        ip('-n', self.ns[host], 'link', 'set', inner, 'name', 'eth0')

    def log_path(self, host: str) -> Path:
        return Path('/tmp') / f'{self.prefix}{host}-impaired_link.log'

    def relay_log(self, host: str) -> str:
        return self.log_path(host).read_text(errors='replace')

    def stop_relays(self) -> dict[str, dict]:
        """Stop every impaired link's relay; {host: its counts per direction} (those it printed)."""
        counts = {}
        for host, (proc, log) in self.relays.items():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            log.close()
            for line in self.relay_log(host).splitlines():
                if line.startswith('impaired_link: {'):
                    counts[host] = json.loads(line.split(': ', 1)[1])
            self.log_path(host).unlink(missing_ok=True)
        self.relays = {}
        return counts

    def link_down(self, host: str) -> None:
        """Cut ``host``'s link (it must be an impaired one): 100 % loss both ways, multicast
        included, for everything but its camera's traffic with the world host. The kernel here
        has no netem qdisc nor tc filter actions (tried), so the relay does it."""
        self.relays[host][0].send_signal(signal.SIGUSR1)

    def link_up(self, host: str) -> None:
        self.relays[host][0].send_signal(signal.SIGUSR2)

    def names(self) -> list[str]:
        return [*self.ns.values(), self.bridge]

    def exec_prefix(self, host: str) -> list[str]:
        """Command prefix that runs the rest in ``host`` with the test network's DDS settings
        (``ip netns exec`` and ``env`` both exec, so the process started is the command itself).
        SIGINT and SIGTERM are reset to their defaults: a pytest started in the background of a
        non-interactive shell ignores SIGINT, its children inherit that, and a bash launcher
        cannot trap a signal ignored at its start, so Ctrl-C would not stop it."""
        unset = [a for v in DDS_UNSET for a in ('-u', v)]
        return ['ip', 'netns', 'exec', self.ns[host], 'env', '--default-signal=INT,TERM', *unset,
                *(f'{k}={v}' for k, v in DDS_ENV.items())]

    def routes(self, host: str) -> set[str]:
        """Destinations of the host's IPv4 routes (main table)."""
        return {r['dst'] for r in json.loads(ip('-n', self.ns[host], '-j', '-4', 'route', 'show').stdout)}

    def host_of(self, pid: int) -> str | None:
        """The host whose namespace ``pid`` runs in (None: another one, or none of ours)."""
        names = ip('netns', 'identify', str(pid), check=False).stdout.split()
        return next((h for h, ns in self.ns.items() if ns in names), None)

    def eth0_bytes(self, host: str) -> tuple[int, int]:
        """(received, sent) bytes of the host's eth0 so far."""
        stats = json.loads(ip('-n', self.ns[host], '-j', '-s', 'link', 'show', 'eth0').stdout)[0]['stats64']
        return stats['rx']['bytes'], stats['tx']['bytes']

    def added_host_links(self) -> set[str]:
        """Interfaces the root namespace has now and did not have before build() (none, ever)."""
        return root_links() - self.host_links

    def leftovers(self) -> tuple[list[str], dict[str, list[int]]]:
        """(namespaces of this run still there, {namespace: pids still running in it})."""
        left = [n for n in netns_names() if n.startswith(self.prefix)]
        return left, {n: netns_pids(n) for n in left if netns_pids(n)}

    def teardown(self) -> None:
        self.stop_relays()
        remove_namespaces(self.names())


def start_observer(launch, network: Network, verdict_path, timeout: float, *args):
    """episode_observer.py (ARGS) on the GCU host, listening; it writes its verdict to
    ``verdict_path``."""
    observer = launch.cmd([*network.exec_prefix('gcu'), sys.executable,
                           harness.ROOT / 'tests' / 'graph' / 'episode_observer.py',
                           '--cameras', ','.join(CAMS), '--out', verdict_path,
                           '--timeout', timeout, *args], name='observer')
    assert observer.wait_for_log('episode_observer: listening', 30.0), observer.log()
    return observer


def start_graph(launch, network: Network, tmp_path, scenario: str, *lcu_args) -> dict:
    """The graph, each part on its host: sim_node on the world host, one ``launch_lcu.sh --driver
    none --sim-detections --policy rule LCU_ARGS`` per camera, ``launch_gcu.sh`` on the GCU host.
    Returns {'world': proc, 'gcu': (proc, log_dir), cam: (proc, log_dir) per camera}; every log
    dir is in ``network.log_dirs`` (teardown kills a killed launcher's children)."""
    world = launch.cmd([*network.exec_prefix('world'), harness.executable('ptz_sim_node', 'sim_node'),
                        *harness.ros_args({'scenario': scenario, 'seed': 0})], name='sim_node')
    out = {'world': world}
    for cam in CAMS:
        d = tmp_path / f'lcu-{cam}'
        network.log_dirs.append(d)
        out[cam] = (lt.start(launch, 'launch_lcu.sh', '--driver', 'none', '--camera', cam,
                             '--sim-detections', '--policy', 'rule', *lcu_args, log_dir=d,
                             name=f'lcu-{cam}', prefix=network.exec_prefix(cam)), d)
    d = tmp_path / 'gcu'
    network.log_dirs.append(d)
    out['gcu'] = (lt.start(launch, 'launch_gcu.sh', '--cameras', ','.join(CAMS), log_dir=d,
                           name='gcu', prefix=network.exec_prefix('gcu')), d)
    return out


def _stale_namespaces() -> list[str]:
    """Namespaces of earlier runs of this test whose pytest is gone (killed before teardown),
    and any of this pid's own (a dead process that had it earlier)."""
    stale = []
    for name in netns_names():
        pid = name[len(PREFIX):].split('-')[0] if name.startswith(PREFIX) else ''
        if pid.isdigit() and (int(pid) == os.getpid() or not lt.alive(int(pid))):
            stale.append(name)
    return stale


def _skip_without_netns(prefix: str) -> None:
    """Skip unless this process can make a namespace with a bridge and a veth pair in it."""
    if shutil.which('ip') is None:
        pytest.skip('network namespaces: the ip command (iproute2) is not installed')
    probe = f'{prefix}probe'
    res = ip('netns', 'add', probe, check=False)
    if res.returncode != 0:
        pytest.skip(f'network namespaces unavailable here (ip netns add needs CAP_SYS_ADMIN and '
                    f'CAP_NET_ADMIN): {res.stderr.strip()}')
    try:
        for args in (('link', 'add', 'br0', 'type', 'bridge'),
                     ('link', 'add', 'va', 'type', 'veth', 'peer', 'name', 'vb')):
            res = ip('-n', probe, *args, check=False)
            if res.returncode != 0:
                pytest.skip(f'cannot build a test network here (needs CAP_NET_ADMIN, bridge and veth '
                            f'support): ip {" ".join(args)}: {res.stderr.strip()}')
    finally:
        ip('netns', 'del', probe, check=False)


@pytest.fixture
def network(launch, request):
    """The test network, built; at teardown the processes ``launch`` started are stopped and the
    namespaces removed, whatever the test did. Parametrised indirectly with {host: (delay_s,
    loss)}, those hosts get an impaired link (``Network``)."""
    prefix = f'{PREFIX}{os.getpid()}-'
    remove_namespaces(_stale_namespaces())
    _skip_without_netns(prefix)
    net = Network(prefix, HOSTS, SUBNET, impaired=getattr(request, 'param', None))
    try:
        net.build()
        added = net.added_host_links()
        assert not added, f'building the test network added {sorted(added)} to the host namespace'
        yield net
    finally:
        for proc in reversed(launch.procs):   # GCU, LCUs, world, observer
            proc.stop(timeout=15.0)           # SIGINT (a launcher stops its nodes), SIGTERM, SIGKILL
        for d in net.log_dirs:
            lt.kill_leftovers(d)              # children of a launcher that had to be killed
        net.teardown()
        left, pids = net.leftovers()
        added = net.added_host_links()
        assert not left and not pids and not added, \
            f'left behind: namespaces {left}, processes {pids}, host interfaces {sorted(added)}'
