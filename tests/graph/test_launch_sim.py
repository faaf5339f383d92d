"""scripts/launch_sim.sh starts the real simulated graph (sim_node, one LEA per camera, gpa_node)
as separate processes: an episode completes with the planner in the loop and every target the
simulator counts as enhanced met the success rule on the detections it published; the pooled
mode runs every camera's LEA, with its own parameters, in one process; Ctrl-C and SIGTERM stop
every child cleanly; a node that dies takes the launcher down with a non-zero status, or with
--respawn N is started again up to N times."""
import os
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, SimMetrics, SimTruth

from graph import launch_tools as lt
from graph.episode_check import DEEP, EpisodeStreams, success_rule_check

CAMS = ('cam0', 'cam1', 'cam2')


@pytest.fixture
def log_dir(tmp_path):
    d = tmp_path / 'graph'
    yield d
    lt.kill_leftovers(d)


@pytest.mark.slow
def test_launch_sim_completes_an_episode_with_the_planner_under_the_success_rule(ros, launch, log_dir):
    t0 = time.monotonic()
    ep = EpisodeStreams(ros, CAMS)
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'figure11_two_targets', '--policy', 'rule',
                    log_dir=log_dir)
    kids = lt.wait_children(log_dir, ['sim_node', 'gpa_node', *(f'lea_node_{c}' for c in CAMS)], 20.0)

    # The episode: until the simulator counts every target as enhanced.
    finished = ros.spin_until(ep.done, 45.0)
    episode_s = time.monotonic() - t0
    last = ep.last_tick()
    ros.spin_until(lambda: ep.caught_up(last), 10.0)
    assert finished, (f'not every target enhanced in {episode_s:.0f} s: '
                      f'{ep.metrics[-1] if ep.metrics else "no /sim/metrics"}\n{lt.all_logs(log_dir)}')
    # The success rule on every enhanced target, and the planner in the loop.
    confirmed, window = ep.check(last)

    # Ctrl-C: every node stops cleanly, the launcher exits 0.
    os.kill(proc.popen.pid, signal.SIGINT)
    rc = lt.wait_exit(proc, 30.0)
    assert rc == 0, proc.log()
    assert 'every node stopped cleanly' in proc.log()
    assert lt.left_running(log_dir) == []
    assert set(kids) == {'sim_node', 'gpa_node', *(f'lea_node_{c}' for c in CAMS)}
    got = ep.frames_received(window)
    print(f'episode in {episode_s:.1f} s, confirmed {confirmed}, frames received {got} of '
          f'{len(window)} ticks, whole test {time.monotonic() - t0:.1f} s')


def lea_diagnostics(diags):
    """{camera: {key: value}} of the LEAs' /diagnostics."""
    out = {}
    for d in diags:
        for st in d.status:
            if ': ' in st.name and st.name.split(': ')[0].endswith('lea_node'):
                out[st.hardware_id] = {kv.key: kv.value for kv in st.values}
    return out


@pytest.mark.slow
def test_pooled_mode_runs_every_lea_in_one_process_and_sigterm_stops_all(ros, launch, log_dir, tmp_path):
    params = tmp_path / 'lea.yaml'
    params.write_text('/**:\n  ros__parameters:\n    policy: rule\n'
                      '/cam1/lea_node:\n  ros__parameters:\n    policy: noop\n    max_steps: 7\n')
    diags = ros.collect(DiagnosticArray, '/diagnostics', DEEP)
    status = {c: ros.collect(LeaStatus, f'/{c}/lea/status', DEEP) for c in CAMS}
    assigns = ros.collect(AssignmentArray, '/gpa/assignments', DEEP)
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'demo', '--pooled', '--lea-params', params,
                    log_dir=log_dir)
    kids = lt.wait_children(log_dir, ['sim_node', 'lea_pool', 'gpa_node'], 20.0)
    assert set(kids) == {'sim_node', 'lea_pool', 'gpa_node'}   # one process for all LEAs

    # Every camera's LEA is up, in its namespace, with its own parameters, and takes the
    # planner's tasks.
    def ready():
        d = lea_diagnostics(diags)
        return set(d) == set(CAMS) and all(
            any(s.state != LeaStatus.STATE_IDLE for s in status[c]) for c in CAMS)
    assert ros.spin_until(ready, 40.0), (lea_diagnostics(diags), lt.all_logs(log_dir))
    d = lea_diagnostics(diags)
    assert {c: d[c]['policy'] for c in CAMS} == {'cam0': 'rule', 'cam1': 'noop', 'cam2': 'rule'}
    assert {s.max_steps for s in status['cam1']} == {7} and {s.max_steps for s in status['cam0']} == {40}
    assert ros.spin_until(lambda: bool(assigns), 10.0)   # re-sent every second
    assert {a.camera_id for a in assigns[-1].assignments} == set(CAMS)
    assert all(s.global_target_id >= 0 for c in CAMS for s in status[c] if s.state != LeaStatus.STATE_IDLE)
    log = lt.node_log(log_dir, 'lea_pool')
    assert 'lea_pool: 3 LEAs on one executor: cam0, cam1, cam2' in log, log

    # SIGTERM (what a service manager sends): every node stops cleanly, exit 0.
    os.kill(proc.popen.pid, signal.SIGTERM)
    rc = lt.wait_exit(proc, 30.0)
    assert rc == 0, proc.log()
    assert 'stopping (SIGTERM)' in proc.log() and 'every node stopped cleanly' in proc.log()
    assert lt.left_running(log_dir) == []


@pytest.mark.slow
def test_a_node_that_dies_stops_the_graph_with_a_nonzero_exit(ros, launch, log_dir):
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'single_camera', '--policy', 'rule',
                    log_dir=log_dir)
    kids = lt.wait_children(log_dir, ['sim_node', 'lea_node_cam0', 'gpa_node'], 20.0)
    ros.wait_for_message(LeaStatus, '/cam0/lea/status', timeout=40.0)
    os.kill(kids['sim_node'], signal.SIGKILL)      # the simulator dies, as a crashed driver would
    rc = lt.wait_exit(proc, 30.0)
    assert rc == 1, proc.log()
    assert 'sim_node was killed by SIGKILL' in proc.log(), proc.log()
    assert lt.left_running(log_dir) == []


@pytest.mark.slow
def test_respawn_restarts_a_dead_node_until_its_restarts_are_spent(ros, launch, log_dir):
    """--respawn 1: a SIGKILLed LEA is started again (same command, same log) and publishes
    again; killed a second time, with its one restart spent, it stops the graph as without
    --respawn."""
    statuses = ros.collect(LeaStatus, '/cam0/lea/status', DEEP)
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'single_camera', '--policy', 'rule',
                    '--respawn', '1', log_dir=log_dir)
    kids = lt.wait_children(log_dir, ['sim_node', 'lea_node_cam0', 'gpa_node'], 20.0)
    assert ros.spin_until(lambda: statuses, 40.0), proc.log()
    first = kids['lea_node_cam0']
    os.kill(first, signal.SIGKILL)
    killed = time.monotonic()
    deadline = killed + 30.0
    while lt.children(log_dir)['lea_node_cam0'] == first and time.monotonic() < deadline:
        ros.spin_for(0.05)
    respawned = time.monotonic() - killed
    second = lt.children(log_dir)['lea_node_cam0']
    assert second != first and lt.alive(second), proc.log()
    statuses.clear()
    assert ros.spin_until(lambda: statuses, 30.0), lt.node_log(log_dir, 'lea_node_cam0')
    publishing = time.monotonic() - killed
    assert 'lea_node_cam0 was killed by SIGKILL (status 137); respawning in 0.500 s (1 of 1)' in proc.log()
    assert lt.alive(kids['sim_node']) and lt.alive(kids['gpa_node'])     # the others untouched
    assert lt.node_log(log_dir, 'lea_node_cam0').count('lea_node for cam0') == 2  # one log, both runs

    os.kill(second, signal.SIGKILL)           # no restart left: the graph stops, status 1
    rc = lt.wait_exit(proc, 30.0)
    assert rc == 1, proc.log()
    assert proc.log().count('respawning') == 1 and 'stopping the others' in proc.log()
    assert lt.left_running(log_dir) == []
    print(f'respawn: new lea_node process {respawned:.2f} s after the SIGKILL (0.5 s backoff), '
          f'its first lea/status {publishing:.2f} s after')


@pytest.mark.slow
def test_a_node_that_fails_at_start_stops_the_graph_with_a_nonzero_exit(launch, log_dir, tmp_path):
    bad = tmp_path / 'gpa.yaml'
    bad.write_text(f'/**:\n  ros__parameters:\n    weights: {tmp_path / "missing.pt"}\n')
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'single_camera', '--gpa-params', bad,
                    log_dir=log_dir)
    rc = lt.wait_exit(proc, 50.0)
    assert rc == 1, proc.log()
    assert 'gpa_node exited with status 2' in proc.log(), proc.log()
    assert 'missing.pt' in lt.node_log(log_dir, 'gpa_node')
    # Its one-line error is on the launcher's console too, just before the verdict.
    lines = proc.log().splitlines()
    verdict = next(i for i, line in enumerate(lines) if 'gpa_node exited with status 2' in line)
    assert lines[verdict - 1].startswith('gpa_node: ') and 'missing.pt' in lines[verdict - 1], proc.log()
    assert lt.left_running(log_dir) == []


def _frame(stamp_ns, cam, confs):
    from ptz_interfaces.msg import Detection
    m = DetectionArray(camera_id=cam)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    m.detections = [Detection(truth_id=t, confidence=c) for t, c in confs.items()]
    return m


def _tick(step, enhanced):
    from ptz_interfaces.msg import TruthTarget
    t = SimTruth(step=step, targets=[TruthTarget(id=i, enhanced=e) for i, e in enumerate(enhanced)])
    m = SimMetrics(step=step, num_targets=len(enhanced), num_enhanced=sum(enhanced))
    t.header.stamp.sec, t.header.stamp.nanosec = divmod(step * 10**8, 10**9)
    m.header.stamp = t.header.stamp
    return t, m


def test_success_rule_check_fails_when_the_simulator_and_the_rule_disagree():
    """The episode test's checker can fail: flagged after two frames at 0.9, flagged late,
    never flagged after a run, a window not received at all, metrics that disagree with truth;
    three frames in a row flagged at the third are accepted, with one frame not received too."""
    def episode(confs, flag_at):
        truths, metrics, dets = [], [], {'cam0': []}
        for step, c in enumerate(confs):
            t, m = _tick(step, [step >= flag_at])
            truths.append(t)
            metrics.append(m)
            if c is not None:     # None: a frame this subscriber did not receive
                dets['cam0'].append(_frame(step * 10**8, 'cam0', {0: c}))
        return truths, metrics, dets
    assert success_rule_check(*episode([0.5, 0.91, 0.95, 0.9, 0.3], 3)) == {0: ('cam0', 3)}
    assert success_rule_check(*episode([0.5, 0.91, None, 0.9, 0.3, 0.2, 0.1, 0.1, 0.1, 0.1], 3),
                              max_missing=0.1) == {0: ('cam0', 3)}
    assert success_rule_check(*episode([0.5, 0.89, 0.95, 0.9, 0.3], 99)) == {}
    with pytest.raises(AssertionError, match='no camera published 3 consecutive frames'):
        success_rule_check(*episode([0.5, 0.5, 0.91, 0.95], 3))
    with pytest.raises(AssertionError, match='up to step 2, but /sim/truth does not flag it'):
        success_rule_check(*episode([0.91, 0.92, 0.93, 0.94, 0.95], 4))
    with pytest.raises(AssertionError, match='does not flag it'):
        success_rule_check(*episode([0.91, 0.92, 0.93, 0.5], 99))
    with pytest.raises(AssertionError, match='no camera published'):
        success_rule_check(*episode([0.5] * 20 + [None, None, None], 22), max_missing=0.2)
    with pytest.raises(AssertionError, match='frames not received'):
        success_rule_check(*episode([0.5, None, None, 0.5], 99))
    # truth ticks 2 and 3 not received: the flag seen at 4 may have gone up at 3
    truths, metrics, dets = episode([0.5, 0.91, 0.92, 0.93, 0.5] + [0.5] * 15, 3)
    del truths[2:4]
    assert success_rule_check(truths, metrics, dets) == {0: ('cam0', 3)}
    truths, metrics, dets = episode([0.91, 0.92, 0.93, 0.5], 2)
    metrics[3].num_enhanced = 0          # metrics and truth disagree
    with pytest.raises(AssertionError):
        success_rule_check(truths, metrics, dets)
