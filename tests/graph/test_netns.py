"""LCU and GCU on separate hosts (issue 12): every camera's local compute unit, the global
compute unit and the simulated world each run in a network namespace of their own, joined by a
bridge (``graph.netns``: topology, DDS confinement, teardown); DDS discovers across that test
network only, an episode completes there under the success rule with the planner in the loop,
and everything is torn down afterwards."""
from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest

from graph import launch_tools as lt
from graph.netns import CAMS, HOSTS, SUBNET, network, start_graph, start_observer  # noqa: F401 (network: the fixture)

pytestmark = pytest.mark.slow

SCENARIO = 'figure11_two_targets'
EPISODE_TIMEOUT = 60.0      # s for the observer to see every target enhanced (start-up included)


def test_lcus_and_gcu_on_separate_hosts_complete_an_episode(ros, launch, network, tmp_path):
    t0 = time.monotonic()
    verdict_path = tmp_path / 'verdict.json'
    observer = start_observer(launch, network, verdict_path, EPISODE_TIMEOUT)

    # --no-standalone: the LEA only ever acts on assignments from the GCU's planner, so the
    # episode can only complete if the hosts reach each other.
    graph = start_graph(launch, network, tmp_path, SCENARIO, '--no-standalone')
    world, (gcu, gcu_dir) = graph['world'], graph['gcu']
    lcus = {cam: graph[cam] for cam in CAMS}

    # Every process runs on the host it was started for.
    kids = {cam: lt.wait_children(d, ['lea_node'], 20.0) for cam, (_, d) in lcus.items()}
    kids['gcu'] = lt.wait_children(gcu_dir, ['gpa_node'], 20.0)
    placed = {'world': [world.popen.pid], 'gcu': [observer.popen.pid, gcu.popen.pid,
                                                   *kids['gcu'].values()]}
    for cam, (proc, _) in lcus.items():
        placed[cam] = [proc.popen.pid, *kids[cam].values()]
    assert {h: {network.host_of(p) for p in pids} for h, pids in placed.items()} == \
        {h: {h} for h in placed}

    # The episode, judged inside the test network.
    def logs():
        return '\n'.join([f'----- {p.name} -----\n{p.log()[-1500:]}' for p in (observer, world)]
                         + [lt.all_logs(d) for d in network.log_dirs])
    try:
        rc = observer.popen.wait(timeout=EPISODE_TIMEOUT + 20.0)
    except subprocess.TimeoutExpired:
        raise AssertionError(f'the observer did not finish:\n{logs()}') from None
    assert verdict_path.exists(), f'no verdict (observer exit {rc}):\n{logs()}'
    verdict = json.loads(verdict_path.read_text())
    assert verdict['error'] is None and rc == 0, f'{json.dumps(verdict, indent=1)}\n{logs()}'
    assert verdict['confirmed'] and verdict['last_metrics']['num_enhanced'] == \
        verdict['last_metrics']['num_targets']
    # The observer, on the GCU host, heard the nodes of every other host.
    assert {'/sim_node', '/gpa_node', *(f'/{c}/lea_node' for c in CAMS)} <= set(verdict['nodes']), \
        verdict['nodes']

    # Confinement: no host has a route beyond the test subnet and its multicast ...
    assert {h: network.routes(h) for h in HOSTS} == {h: {f'{SUBNET}.0/24', '224.0.0.0/4'} for h in HOSTS}
    # ... and on this domain, the host's own namespace sees none of the graph.
    ros.spin_for(2.0)
    seen = {f'{ns.rstrip("/")}/{n}' for n, ns in ros.node.get_node_names_and_namespaces()}
    assert seen <= {f'/{ros.node.get_name()}'}, f'graph nodes visible from the root namespace: {seen}'
    assert ros.node.count_publishers('/sim/truth') == 0
    # ... and the data crossed the bridge: every host sent and received on its eth0 (the LCUs
    # get their camera's video from the world host).
    traffic = {h: network.eth0_bytes(h) for h in HOSTS}
    assert all(rx > 100_000 and tx > 100_000 for rx, tx in traffic.values()), traffic
    assert all(traffic[c][0] > 5_000_000 for c in CAMS), traffic

    # Ctrl-C, one launcher at a time (LCUs, then the GCU), then the world: all stop cleanly.
    for proc in [p for p, _ in lcus.values()] + [gcu]:
        proc.popen.send_signal(signal.SIGINT)
        assert lt.wait_exit(proc, 30.0) == 0, proc.log()
        assert 'every node stopped cleanly' in proc.log(), proc.log()
    world.popen.send_signal(signal.SIGINT)
    assert lt.wait_exit(world, 30.0) in (0, 130), world.log()
    for d in network.log_dirs:
        assert lt.left_running(d) == [], lt.all_logs(d)

    # Nothing is left: no namespace of this run, no process in one, nothing new on the host.
    network.teardown()
    assert network.leftovers() == ([], {})
    assert network.added_host_links() == set()
    print(f'episode in {verdict["episode_s"]:.1f} s (observer), confirmed {verdict["confirmed"]}, '
          f'frames {verdict["frames"]} of {verdict["ticks"]} ticks, eth0 rx/tx bytes {traffic}, '
          f'whole test {time.monotonic() - t0:.1f} s')
