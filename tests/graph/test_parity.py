"""Parity: the same scenarios through the ROS graph (scripts/graph_eval.py, which the demo runs)
and in the fast simulator (evaluate's gnn runner, same weights, LEA and episode rule) give
metrics within a stated tolerance, and each scenario's bag scores as the live run did.

Tolerance, on the means over the scenarios (2 targets each):

- VERA within 0.25, one target in four: both sides enhance every target of these scenarios in
  nearly every run, so a miss on the graph side means it lost time, not that it plans otherwise;
- EAC within 0.10;
- ACR within 0.35: ACR averages coverage over the steps, and these episodes have 1 to 5 steps,
  so one step end that catches a target outside every view moves it by 25 to 50 points;
- ACR_time within 0.20: it averages over every frame (about 100 per episode), so a single
  moment weighs little, but the graph's episodes run a few frames longer or shorter.

Why the two may differ at all: the graph runs in wall-clock time with asynchronous processes
(best-effort frames dropped, decision and command latency, the planner's trigger checked at
10 Hz, a loaded machine slowing the simulator). sim_node's World draws its noise per (seed,
camera, target, frame) as the fast simulator's does, but the cameras look where they look only
where the two timings agree.
"""
import json
import subprocess
import sys

import pytest

from harness import ROOT
from ptz_lab.metrics import summarise
from ptz_lab.stream_record import episode_from_bag

SCENARIOS = ('base:0', 'base:2')
TOLERANCE = {'VERA': 0.25, 'EAC_mean': 0.10, 'ACR': 0.35, 'ACR_time': 0.20}

pytestmark = pytest.mark.slow   # two graph episodes through scripts/graph_eval.py


@pytest.fixture(scope='module')
def result(tmp_path_factory):
    import os
    import harness
    lease = harness.DomainLease()
    out = tmp_path_factory.mktemp('parity') / 'run'
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    try:
        proc = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'graph_eval.py'),
                               '--scenarios', ','.join(SCENARIOS), '--out', str(out),
                               '--max-wall', '150'], env=env, capture_output=True, text=True,
                              timeout=600)
    finally:
        lease.release()
    assert proc.returncode == 0, proc.stderr[-6000:]
    data = json.loads((out / 'metrics.json').read_text())
    data['stdout'] = proc.stdout
    return data, out


def test_every_scenario_completes_an_episode_through_the_graph(result):
    data, out = result
    assert [r['scenario'] for r in data['rows']] == list(SCENARIOS)
    for r in data['rows']:
        assert r['end'] in ('all_enhanced', 'max_steps', 'max_episode_time'), r
        assert r['metrics']['episodes'] == 1
    # The table the demo prints has a row per scenario and one for all of them.
    rows = [line for line in data['stdout'].splitlines() if line.startswith('| ')]
    assert len(rows) == 1 + len(SCENARIOS) + 1, data['stdout']


def test_graph_and_fast_simulator_agree_within_tolerance(result):
    data, _ = result
    ros, fast = data['ros'], data['fast']
    for key, tol in TOLERANCE.items():
        assert abs(ros[key] - fast[key]) <= tol, \
            f'{key}: graph {ros[key]:.3f}, fast {fast[key]:.3f} (tolerance {tol})'


def test_each_bag_scores_as_the_live_run(result):
    data, out = result
    for r in data['rows']:
        folder = out / r['scenario'].replace(':', '-')
        bag = episode_from_bag(folder / 'bag')
        # JSON keys are strings: the decision steps the live listener heard, and their stamps.
        # The recorder stops after the listener, so the bag may hold later decisions too.
        live = {int(k): v for k, v in r['decision_stamps'].items()}
        heard = {k: v for k, v in bag.contents()['decisions'].items() if k <= max(live)}
        assert heard == live, 'the bag lacks or restamps decisions the live run heard'
        assert summarise([bag.record()]) == r['metrics']
        pictures = [folder / name for name in r['images']]
        assert len(pictures) == r['cameras']
        assert all(p.stat().st_size > 1000 for p in pictures)
