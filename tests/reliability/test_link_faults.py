"""Issue 23, item 1: the link between one LCU and the GCU is cut and restored, ten times, on the
multi-host test network (``graph.netns``: world, cam0-2 and gcu hosts, one namespace each).

cam1's LCU host is joined to the test network by ``graph.impaired_link`` (no delay, no loss),
and each cut takes that link down: 100 % loss both ways, to and from every host, discovery
multicast included (the kernel here has no netem, so the relay does it). The world host, which
plays cam1's camera, still reaches the LCU, as a camera wired to its LCU would. Measured per
cut, from a recorder on the GCU host (``plan_recorder.py``, arrival times on the machine's one
monotonic clock):

- *detection*: the planner's first decision without cam1 (its lea/status went silent);
- whether cam1's target went to another camera in that decision;
- *rejoin*: after the restore, the first decision with cam1 in it again.

The first cut lasts longer than the LEAs' standalone timeout: cam1's LEA, hearing no planner,
goes on alone (its log says so, with the time). Teardown (the ``network`` fixture) stops every
process and removes every namespace, also when the test fails."""
from __future__ import annotations

import json
import re
import statistics
import sys
import time

import pytest
from ptz_interfaces.msg import LeaStatus

import harness
from graph import launch_tools as lt
from graph.netns import CAMS, network, start_graph, start_observer  # noqa: F401 (network: the fixture)

pytestmark = pytest.mark.slow

SCENARIO = 'figure11_two_targets'
VICTIM = 'cam1'
CUTS = 10
FIRST_CUT_S = 7.0     # longer than the LEAs' standalone_timeout (5 s)
CUT_S = 2.0           # the other cuts: longer than the planner's stale_timeout (1.5 s)
RESTORED_S = 2.5      # s between a restore and the next cut (the rejoin, about 1 s, fits)
STANDALONE_LOG = re.compile(r'\[INFO\] \[(\d+\.\d+)\] \[cam1\.lea_node\]: no assignment for [\d.]+ s: standalone mode')


def records(path) -> list[dict]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        return []
    return [json.loads(line) for line in text.splitlines() if line.endswith('}')]


def decisions(path, since: float) -> list[dict]:
    return [r for r in records(path) if r['topic'] == '/gpa/assignments' and r['t'] >= since]


def wait_decision(ros, path, since: float, pred, timeout: float) -> dict | None:
    found = []

    def check():
        found[:] = [r for r in decisions(path, since) if pred(r)][:1]
        return bool(found)
    ros.spin_until(check, timeout)
    return found[0] if found else None


@pytest.mark.parametrize('network', [{VICTIM: (0.0, 0.0)}], indirect=True)
def test_one_lcus_link_cut_ten_times_is_planned_without_and_rejoins(ros, launch, network, tmp_path):
    t0 = time.monotonic()
    plan = tmp_path / 'plan.jsonl'
    recorder = launch.cmd([*network.exec_prefix('gcu'), sys.executable,
                           harness.ROOT / 'tests' / 'reliability' / 'plan_recorder.py',
                           '--cameras', ','.join(CAMS), '--out', plan], name='recorder')
    assert recorder.wait_for_log('plan_recorder: listening', 30.0), recorder.log()
    graph = start_graph(launch, network, tmp_path, SCENARIO)
    dirs = {cam: graph[cam][1] for cam in CAMS}

    def logs():
        return '\n'.join([lt.all_logs(d) for d in network.log_dirs] + [recorder.log()[-1500:]])

    everyone = lambda r: set(r['rows']) == set(CAMS)       # noqa: E731
    assert wait_decision(ros, plan, 0.0, everyone, 60.0), logs()

    detect, rejoin, handed, had_target, no_spare = [], [], 0, 0, 0
    standalone_after = None
    held = 0
    for k in range(CUTS):
        cut_wall, cut = time.time(), time.monotonic()
        network.link_down(VICTIM)
        out = wait_decision(ros, plan, cut, lambda r: VICTIM not in r['rows'], 10.0)
        assert out is not None, f'cut {k}: the planner never planned without {VICTIM}\n{logs()}'
        detect.append(out['t'] - cut)
        # The victim's task: its row in the last decision before that one (the planner may
        # still have decided with it just after the cut, before it went stale).
        before = [r for r in decisions(plan, 0.0) if r['t'] < out['t'] and VICTIM in r['rows']][-1]
        target = before['rows'][VICTIM]
        lea_before = [r for r in records(plan) if r['topic'] == f'/{VICTIM}/lea/status' and r['t'] < cut]
        if lea_before and lea_before[-1]['state'] == LeaStatus.STATE_DONE and lea_before[-1]['target'] == target:
            held, target = held + 1, -1   # a hold on a target it enhanced: no task to hand over
        if target >= 0:
            had_target += 1
            if target in out['rows'].values():
                handed += 1
            elif set(out['locked']) >= set(CAMS) - {VICTIM}:
                no_spare += 1        # every other camera still on its own task: it waits
        ros.spin_for(max(0.0, cut + (FIRST_CUT_S if k == 0 else CUT_S) - time.monotonic()))
        if k == 0:
            hits = [float(m.group(1)) for m in STANDALONE_LOG.finditer(lt.node_log(dirs[VICTIM], 'lea_node'))]
            assert hits, f'{VICTIM} did not go on alone\n{lt.node_log(dirs[VICTIM], "lea_node")[-2000:]}'
            standalone_after = hits[-1] - cut_wall
        restored = time.monotonic()
        network.link_up(VICTIM)
        back = wait_decision(ros, plan, restored, lambda r: VICTIM in r['rows'], 15.0)
        assert back is not None, f'cut {k}: {VICTIM} never rejoined the plan\n{logs()}'
        rejoin.append(back['t'] - restored)
        ros.spin_for(max(0.0, restored + RESTORED_S - time.monotonic()))

    counts = network.stop_relays()[VICTIM]
    print(f'{CUTS} cuts of {VICTIM}\'s link ({counts["inner_to_outer"]["cut"]} frames out and '
          f'{counts["outer_to_inner"]["cut"]} in dropped by the cuts): planned without {VICTIM} after median '
          f'{statistics.median(detect):.2f} s, max {max(detect):.2f} s (stale_timeout 1.5 s); its '
          f'target on another camera in that decision {handed} of {had_target} times (no spare '
          f'camera, every other one locked on its task, {no_spare} times; {held} times it held a '
          f'target it had enhanced, no task); rejoined the '
          f'plan after median {statistics.median(rejoin):.2f} s, max {max(rejoin):.2f} s; '
          f'{VICTIM}\'s LEA on its own {standalone_after:.2f} s into the first cut '
          f'(standalone_timeout 5 s); whole test {time.monotonic() - t0:.1f} s')
    # The targets are 2 s (stale) and 5 s (rejoin): the medians must meet them; single
    # cuts may take longer on a loaded 2-core CI machine (3.9 s seen once), so the bound on the
    # worst is looser, and the figures above say what was measured.
    assert statistics.median(detect) <= 2.0 and max(detect) <= 5.0, detect
    assert statistics.median(rejoin) <= 5.0 and max(rejoin) <= 10.0, rejoin
    assert handed + no_spare == had_target and handed >= had_target // 2, (handed, no_spare, had_target)
    assert standalone_after is not None and 4.0 <= standalone_after <= 6.5
    assert counts['inner_to_outer']['cut'] > 0 and counts['outer_to_inner']['cut'] > 0, counts


# ---- 200 ms delay with 10 % loss ----------------------------------------------------------------

IMPAIRMENT = (0.2, 0.1)       # one-way delay (s) and loss per frame, each direction
SLOW = 'cam0'                 # the camera that enhances a target in this scenario
EPISODE_TIMEOUT = 90.0

ECHO = '''import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(('0.0.0.0', int(sys.argv[1])))
s.settimeout(30.0)
print('echo: ready', flush=True)
while True:
    data, peer = s.recvfrom(2048)
    if data == b'end':
        break
    s.sendto(data, peer)
'''

PROBE = '''import json, socket, sys, time
host, port, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setblocking(False)
sent, rtt = {}, {}
start = time.monotonic()
while time.monotonic() < start + n * 0.05 + 1.5:
    k = len(sent)
    if k < n and time.monotonic() >= start + k * 0.05:
        sent[k] = time.monotonic()
        s.sendto(str(k).encode(), (host, port))
    try:
        k = int(s.recv(2048))
        rtt[k] = time.monotonic() - sent[k]
    except BlockingIOError:
        time.sleep(0.002)
for _ in range(5):
    s.sendto(b'end', (host, port))
print(json.dumps(sorted(rtt.values())))
'''


def udp_round_trips(launch, network, a: str, b: str, n: int = 40) -> list[float]:
    """Round-trip times (s) of ``n`` UDP probes from host ``a`` to an echo on host ``b``, 50 ms
    apart; a lost probe or reply has none."""
    echo = launch.cmd([*network.exec_prefix(b), sys.executable, '-c', ECHO, '47999'], name='echo')
    assert echo.wait_for_log('echo: ready', 10.0), echo.log()
    probe = launch.cmd([*network.exec_prefix(a), sys.executable, '-c', PROBE,
                        network.addr[b], '47999', str(n)], name='probe')
    assert lt.wait_exit(probe, 30.0) == 0, probe.log()
    echo.stop()
    return json.loads(probe.log().strip().splitlines()[-1])


@pytest.mark.parametrize('network', [{SLOW: IMPAIRMENT}], indirect=True)
def test_an_episode_completes_with_one_lcu_behind_200ms_delay_and_10pct_loss(ros, launch, network, tmp_path):
    """cam0's LCU host reaches the others (the GCU among them) over ``graph.impaired_link``:
    200 ms each way and 10 % of the frames lost each way; its camera (the world host) stays
    wired to it directly. With --no-standalone cam0 acts only on the planner's assignments, so
    every one of them crossed that link."""
    t0 = time.monotonic()
    verdict_path = tmp_path / 'verdict.json'
    # The slow camera may get its first task only after the others enhanced both targets.
    observer = start_observer(launch, network, verdict_path, EPISODE_TIMEOUT, '--idle-cameras-ok')
    graph = start_graph(launch, network, tmp_path, SCENARIO, '--no-standalone')

    def logs():
        return '\n'.join([observer.log()[-1500:]] + [lt.all_logs(d) for d in network.log_dirs])
    assert lt.wait_exit(observer, EPISODE_TIMEOUT + 30.0) is not None, logs()
    verdict = json.loads(verdict_path.read_text())
    assert verdict['error'] is None, f'{json.dumps(verdict, indent=1)}\n{logs()}'
    assert verdict['last_metrics']['num_enhanced'] == verdict['last_metrics']['num_targets']
    assert f'/{SLOW}/lea_node' in verdict['nodes'], verdict['nodes']
    # With --no-standalone, a task of cam0's LEA is one of the planner's, over the slow link.
    tasks = re.findall(r'assignment step (\d+): target (\d+) ->', lt.node_log(graph[SLOW][1], 'lea_node'))
    assert tasks, lt.node_log(graph[SLOW][1], 'lea_node')[-2000:]

    rtts = udp_round_trips(launch, network, SLOW, 'gcu')
    counts = network.stop_relays()[SLOW]
    lost = {way: c['dropped'] / max(1, c['dropped'] + c['delayed']) for way, c in counts.items()}
    print(f'{SLOW} behind {IMPAIRMENT[0] * 1000:.0f} ms each way and {IMPAIRMENT[1]:.0%} loss each '
          f'way: episode completed in {verdict["episode_s"]:.1f} s (observer), targets confirmed by '
          f'{verdict["confirmed"]}, {SLOW} took {len(tasks)} tasks; frames dropped {lost["inner_to_outer"]:.1%} out, '
          f'{lost["outer_to_inner"]:.1%} in (of {counts["inner_to_outer"]["read"]} and '
          f'{counts["outer_to_inner"]["read"]} frames); UDP probes {SLOW}->gcu: '
          f'{len(rtts)} of 40 answered, round trip median {statistics.median(rtts):.3f} s; '
          f'whole test {time.monotonic() - t0:.1f} s')
    # The link was what it claims: 2 x 200 ms round trips, about 10 % of the frames lost.
    assert 0.38 <= statistics.median(rtts) <= 0.6, rtts
    assert all(0.07 <= v <= 0.13 for v in lost.values()), counts
    assert counts['inner_to_outer']['delayed'] > 200, counts      # the planner's traffic crossed it
