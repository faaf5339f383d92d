"""Issue 23, item 6: every node of the simulated graph and the recorder publish /diagnostics at
about 1 Hz with their input rates and silent inputs, and ptz_viz's health_node gives one verdict
for the graph on /diagnostics_agg: OK while all is well, STALE naming the node within about
stale_after (5 s) of one dying."""
from __future__ import annotations

import os
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from ptz_common.health import level_value

import harness
from graph import launch_tools as lt

pytestmark = pytest.mark.slow

CAMS = ('cam0', 'cam1', 'cam2')


@pytest.fixture
def log_dir(tmp_path):
    d = tmp_path / 'graph'
    yield d
    lt.kill_leftovers(d)


def level(st) -> int:
    return level_value(st.level)


def values(st) -> dict:
    return {v.key: v.value for v in st.values}


def test_every_node_reports_its_inputs_and_the_graph_has_one_verdict(ros, launch, log_dir, tmp_path):
    diags: list[tuple[float, DiagnosticStatus]] = []
    ros.node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: diags.extend((time.monotonic(), s) for s in m.status), 100)
    agg: list[tuple[float, DiagnosticArray]] = []
    ros.node.create_subscription(DiagnosticArray, '/diagnostics_agg',
                                 lambda m: agg.append((time.monotonic(), m)), 10)
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'demo', '--policy', 'rule',
                    '--respawn', '1', log_dir=log_dir, prefix=('env', 'LAUNCH_RESPAWN_DELAY_MS=5000'))
    launch.cmd([harness.executable('ptz_bag', 'record'), '-o', tmp_path / 'bag', '--topics',
                '/gpa/assignments', *(f'/{c}/lea/status' for c in CAMS)], name='record')
    launch('ptz_viz', 'health_node', params={'stale_after': 5.0})
    kids = lt.wait_children(log_dir, ['sim_node', 'gpa_node', *(f'lea_node_{c}' for c in CAMS)], 20.0)

    def by_name(since):
        out = {}
        for t, s in diags:
            if t >= since:
                out[s.name] = s
        return out

    def verdict(since):
        msgs = [m for t, m in agg if t >= since]
        return msgs[-1].status[0] if msgs else None

    # Steady state: every node's status, with its rates; the graph's verdict OK.
    assert ros.spin_until(lambda: (v := verdict(0.0)) is not None and level(v) == 0
                          and len(by_name(time.monotonic() - 2.0)) >= 9, 60.0), \
        (verdict(0.0), sorted(by_name(0.0)))
    ros.spin_for(2.5)
    now = by_name(time.monotonic() - 2.0)
    names = sorted(now)
    def status(prefix):
        found = [s for n, s in now.items() if n.startswith(prefix)]
        assert found, (prefix, names)
        return values(found[0])
    gpa, rec, sim = status('gpa_node'), status('ptz_bag_record'), status('sim_node')
    assert float(gpa['rate_cam1/detections']) > 5.0 and gpa['stale_inputs'] == 'none', gpa
    assert float(rec['rate_/cam0/lea/status']) > 1.0 and rec['waiting_for'] == 'none', rec
    assert 'step' in sim
    for c in CAMS:
        lea = values(now[f'lea_node: {c}'])
        assert float(lea['rate_ptz/state']) > 5.0 and lea['stale_inputs'] == 'none', lea
    rates = {n: sum(1 for t, s in diags if s.name == n and t >= time.monotonic() - 3.0) / 3.0 for n in names}
    assert all(0.5 <= r <= 2.5 for r in rates.values()), rates          # about 1 Hz each
    ok = verdict(0.0)
    assert level(ok) == 0 and ok.message.startswith('OK: '), ok.message

    # An LEA dies (respawned only 5 s later): the verdict goes STALE and names it.
    os.kill(kids['lea_node_cam1'], signal.SIGKILL)
    killed = time.monotonic()
    assert ros.spin_until(lambda: (v := verdict(killed)) is not None and level(v) == 3
                          and 'cam1' in v.message, 12.0), verdict(killed)
    went_stale = time.monotonic() - killed
    stale = verdict(killed).message
    assert ros.spin_until(lambda: (v := verdict(killed + went_stale)) is not None and level(v) == 0, 40.0), \
        verdict(killed + went_stale)
    back = time.monotonic() - killed
    proc.send_signal(signal.SIGINT)
    lt.wait_exit(proc, 40.0)      # (a loaded machine may need SIGTERM for gpa_node: known limit)
    assert lt.left_running(log_dir) == []
    print(f'diagnostics: {len(names)} statuses at {min(rates.values()):.1f}-{max(rates.values()):.1f} Hz, '
          f'each with input rates (gpa_node cam1/detections {gpa["rate_cam1/detections"]} Hz, recorder '
          f'/cam0/lea/status {rec["rate_/cam0/lea/status"]} Hz); verdict OK; '
          f'lea_node_cam1 SIGKILLed: STALE after {went_stale:.1f} s ("{stale[:90]}"), OK again '
          f'{back:.1f} s after the kill (respawned at 5 s)')
