"""Issue 23, item 5: scripts/soak.sh for half a minute (CI's length; the README gives the
10-minute figures): the graph with the planner, episodes in a loop, everything recorded; every
published message on the recorded topics is in the bag (publisher sequence numbers), memory
no queue grows, no node dies; the memory figures are printed (they are judged at 10 minutes)."""
import json
import subprocess

import pytest

import harness

pytestmark = pytest.mark.slow


def test_a_half_minute_soak_loses_nothing_and_grows_nothing(tmp_path):
    out = tmp_path / 'soak'
    res = subprocess.run(['bash', str(harness.ROOT / 'scripts' / 'soak.sh'), '--minutes', '0.5',
                          '--episode-s', '20', '--out', str(out)],
                         capture_output=True, text=True, timeout=240)
    assert (out / 'soak.json').exists(), res.stderr[-3000:]
    r = json.loads((out / 'soak.json').read_text())
    assert res.returncode == (0 if all(r['checks'].values()) else 1)
    assert r['checks']['all_recorded'] and r['missing'] == 0, r['topics']
    assert r['checks']['no_node_died'], (out / 'launch.log').read_text()[-2000:]
    # Memory is judged at 10 minutes (README): half a minute on a loaded CI machine is still
    # warm-up (13-19 % growth of the LEAs seen there); reported, not asserted.
    assert r['checks']['queues_flat'], {t: (s['latency_ms_first'], s['latency_ms_last']) for t, s in r['topics'].items()}
    assert r['episodes'] >= 1 and r['recorded'] > 1000
    growth = max(v['growth'] for v in r['memory'].values())
    print(f'soak 0.5 min: {r["episodes"]} episodes, {r["recorded"]} messages on {len(r["topics"])} '
          f'topics, 0 missing; resident memory growth after warm-up at most {growth:.1%}; '
          f'no node died')
