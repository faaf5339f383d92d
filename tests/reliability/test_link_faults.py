"""Issue 23, item 1: the link between one LCU and the GCU is cut and restored, ten times, on the
multi-host test network (``graph.netns``: world, cam0-2 and gcu hosts, one namespace each).

Each cut blackholes the unicast path between cam1's LCU host and the GCU host, both ways (the
kernel here has no netem, so neither 100 % loss by tc nor "200 ms delay, 10 % loss" can be made;
that part of the issue is open). The world host, which plays cam1's camera, still reaches the
LCU, as a camera wired to its LCU would. Measured per cut, from a recorder on the GCU host
(``plan_recorder.py``, arrival times on the machine's one monotonic clock):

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

import harness
from graph import launch_tools as lt
from graph.netns import CAMS, network  # noqa: F401 (network: the fixture)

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


def test_one_lcu_cut_from_the_gcu_ten_times_is_planned_without_and_rejoins(ros, launch, network, tmp_path):
    t0 = time.monotonic()
    plan = tmp_path / 'plan.jsonl'
    recorder = launch.cmd([*network.exec_prefix('gcu'), sys.executable,
                           harness.ROOT / 'tests' / 'reliability' / 'plan_recorder.py',
                           '--cameras', ','.join(CAMS), '--out', plan], name='recorder')
    assert recorder.wait_for_log('plan_recorder: listening', 30.0), recorder.log()
    launch.cmd([*network.exec_prefix('world'), harness.executable('ptz_sim_node', 'sim_node'),
                *harness.ros_args({'scenario': SCENARIO, 'seed': 0})], name='sim_node')
    dirs = {}
    for cam in CAMS:
        dirs[cam] = tmp_path / f'lcu-{cam}'
        network.log_dirs.append(dirs[cam])
        lt.start(launch, 'launch_lcu.sh', '--driver', 'none', '--camera', cam, '--sim-detections',
                 '--policy', 'rule', log_dir=dirs[cam], name=f'lcu-{cam}',
                 prefix=network.exec_prefix(cam))
    gcu_dir = tmp_path / 'gcu'
    network.log_dirs.append(gcu_dir)
    lt.start(launch, 'launch_gcu.sh', '--cameras', ','.join(CAMS), log_dir=gcu_dir, name='gcu',
             prefix=network.exec_prefix('gcu'))

    def logs():
        return '\n'.join([lt.all_logs(d) for d in network.log_dirs] + [recorder.log()[-1500:]])

    everyone = lambda r: set(r['rows']) == set(CAMS)       # noqa: E731
    assert wait_decision(ros, plan, 0.0, everyone, 60.0), logs()

    detect, rejoin, handed, had_target = [], [], 0, 0
    standalone_after = None
    for k in range(CUTS):
        before = decisions(plan, 0.0)[-1]
        target = before['rows'].get(VICTIM, -1)
        cut_wall, cut = time.time(), time.monotonic()
        network.cut(VICTIM, 'gcu')
        out = wait_decision(ros, plan, cut, lambda r: VICTIM not in r['rows'], 10.0)
        assert out is not None, f'cut {k}: the planner never planned without {VICTIM}\n{logs()}'
        detect.append(out['t'] - cut)
        if target >= 0:
            had_target += 1
            handed += target in out['rows'].values()
        ros.spin_for(max(0.0, cut + (FIRST_CUT_S if k == 0 else CUT_S) - time.monotonic()))
        if k == 0:
            hits = [float(m.group(1)) for m in STANDALONE_LOG.finditer(lt.node_log(dirs[VICTIM], 'lea_node'))]
            assert hits, f'{VICTIM} did not go on alone\n{lt.node_log(dirs[VICTIM], "lea_node")[-2000:]}'
            standalone_after = hits[-1] - cut_wall
        restored = time.monotonic()
        network.restore(VICTIM, 'gcu')
        back = wait_decision(ros, plan, restored, lambda r: VICTIM in r['rows'], 15.0)
        assert back is not None, f'cut {k}: {VICTIM} never rejoined the plan\n{logs()}'
        rejoin.append(back['t'] - restored)
        ros.spin_for(max(0.0, restored + RESTORED_S - time.monotonic()))

    print(f'{CUTS} cuts of the {VICTIM}-gcu path: planned without {VICTIM} after median '
          f'{statistics.median(detect):.2f} s, max {max(detect):.2f} s (stale_timeout 1.5 s); its '
          f'target on another camera in that decision {handed} of {had_target} times; rejoined the '
          f'plan after median {statistics.median(rejoin):.2f} s, max {max(rejoin):.2f} s; '
          f'{VICTIM}\'s LEA on its own {standalone_after:.2f} s into the first cut '
          f'(standalone_timeout 5 s); whole test {time.monotonic() - t0:.1f} s')
    # The targets are 2 s (stale) and 5 s (rejoin): the medians must meet them; single
    # cuts may take longer on a loaded 2-core CI machine (3.9 s seen once), so the bound on the
    # worst is looser, and the figures above say what was measured.
    assert statistics.median(detect) <= 2.0 and max(detect) <= 5.0, detect
    assert statistics.median(rejoin) <= 5.0 and max(rejoin) <= 10.0, rejoin
    assert standalone_after is not None and 4.0 <= standalone_after <= 6.5
