"""Issue 23, item 2: the simulated graph (scripts/launch_sim.sh, one process per node) keeps
working while its processes die and come back. One launch with ``--respawn`` on the demo scene
(three static targets), one fault after the other:

1. an ``lea_node`` is SIGKILLed mid-task: the planner decides without its camera, its head stops
   (sim_node's deadman, as a driver's), the target goes to another camera; respawned, the camera
   rejoins the plan;
2. ``gpa_node`` is SIGKILLed: the LEAs go on alone at their standalone timeout; respawned, it
   resumes from its checkpoint (``ptz_gpa_node.resume``): the next decision step, and every
   target seen before under the id it had (checked against the simulator's truth). The targets
   are static because a moving one, unseen while the planner is down (up to 20 s on a loaded
   machine), coasts on a velocity fitted to a few noisy foot points, drifts tens of metres off,
   and may come back under a new id when re-identification by look fails: a limit of the
   tracker, which a restart only makes longer, seen in complex_example (README, known limits);
3. ``sim_node`` is SIGKILLed and respawned: the LEAs and the planner, not restarted, get its
   topics again and the planner decides over every camera.

Each figure is printed (``pytest -s``); the README's reliability table quotes them."""
from __future__ import annotations

import math
import os
import re
import signal
import time

import pytest
from ptz_interfaces.msg import AssignmentArray, GlobalTargetArray, LeaStatus, PtzState, SimTruth
from rclpy.qos import qos_profile_sensor_data

from graph import launch_tools as lt
from graph.episode_check import DEEP

CAMS = ('cam0', 'cam1', 'cam2')
WORKING = (LeaStatus.STATE_SLEWING, LeaStatus.STATE_SEARCHING, LeaStatus.STATE_ENHANCING)
RESPAWN_DELAY = 3.0        # s, LAUNCH_RESPAWN_DELAY_MS: long enough to see each fault's effect
STANDALONE_TIMEOUT = 2.0   # s, the LEAs' (5 s by default)

pytestmark = pytest.mark.slow


@pytest.fixture
def log_dir(tmp_path):
    d = tmp_path / 'graph'
    yield d
    lt.kill_leftovers(d)


class Timed:
    """Messages of one topic with their arrival times (time.monotonic())."""

    def __init__(self, ros, msg_type, topic, qos=DEEP):
        self.items: list[tuple[float, object]] = []
        ros.node.create_subscription(msg_type, topic,
                                     lambda m: self.items.append((time.monotonic(), m)), qos)

    def since(self, t: float) -> list:
        return [m for s, m in self.items if s >= t]

    def first(self, t: float, pred):
        """(arrival, message) of the first message from ``t`` on that satisfies ``pred``."""
        return next(((s, m) for s, m in self.items if s >= t and pred(m)), (None, None))


def rows(msg: AssignmentArray) -> dict[str, int]:
    return {a.camera_id: a.global_target_id for a in msg.assignments}


def truth_ids(targets: GlobalTargetArray, truth: Timed, at: float) -> dict[int, int]:
    """{global id: truth id} of the targets that a camera sees in this decision, each matched to
    the nearest truth target of the last /sim/truth before ``at`` when that one is within 10 m
    and the next nearest 5 m further. A coasting track (seen by none) is left out: its
    predicted position can drift metres a second (a velocity fitted to a few noisy foot
    points) and would be matched to whichever target it drifted near."""
    last = [m for s, m in truth.items if s <= at]
    if not last or len(last[-1].targets) < 2:
        return {}
    out = {}
    for g in targets.targets:
        if not (g.position_known and g.observing_cameras):
            continue
        (d1, near), (d2, _) = sorted(
            ((math.hypot(t.position.x - g.position.x, t.position.y - g.position.y), t.id)
             for t in last[-1].targets))[:2]
        if d1 < 10.0 and d2 > d1 + 5.0:
            out[g.id] = near
    return out


def seen(targets: Timed, truth: Timed, since: float, until: float = math.inf) -> set[tuple[int, int]]:
    """(global id, truth id) of every target seen (``truth_ids``) in the decisions between."""
    return {(g, t) for s, m in targets.items if since <= s <= until
            for g, t in truth_ids(m, truth, s).items()}


def kill(log_dir, name: str) -> tuple[int, float]:
    pid = lt.children(log_dir)[name]
    os.kill(pid, signal.SIGKILL)
    return pid, time.monotonic()


def wait_respawned(ros, log_dir, name: str, old: int, timeout: float) -> float:
    assert ros.spin_until(lambda: lt.children(log_dir)[name] != old, timeout), \
        f'{name} was not respawned'
    return time.monotonic()


def test_killed_and_restarted_nodes_leave_a_working_graph(ros, launch, log_dir, tmp_path):
    lea_params = tmp_path / 'lea.yaml'
    lea_params.write_text(f'/**:\n  ros__parameters:\n    standalone_timeout: {STANDALONE_TIMEOUT}\n')
    assign = Timed(ros, AssignmentArray, '/gpa/assignments')
    targets = Timed(ros, GlobalTargetArray, '/gpa/targets')
    truth = Timed(ros, SimTruth, '/sim/truth', qos_profile_sensor_data)
    status = {c: Timed(ros, LeaStatus, f'/{c}/lea/status') for c in CAMS}
    heads = {c: Timed(ros, PtzState, f'/{c}/ptz/state', qos_profile_sensor_data) for c in CAMS}
    proc = lt.start(launch, 'launch_sim.sh', '--scenario', 'demo', '--policy', 'rule',
                    '--standalone', '--respawn', '2', '--lea-params', lea_params,
                    log_dir=log_dir, prefix=('env', f'LAUNCH_RESPAWN_DELAY_MS={int(RESPAWN_DELAY * 1000)}'))
    first = lt.wait_children(log_dir, ['sim_node', 'gpa_node', *(f'lea_node_{c}' for c in CAMS)], 20.0)
    figures = []

    # ---- 1. an LEA dies mid-task -------------------------------------------------------------
    def enhancing():
        # On a task of the planner's (the LEAs may have gone standalone while it started).
        if not assign.items:
            return None
        plan = rows(assign.items[-1][1])
        for c in CAMS:
            st = status[c].since(time.monotonic() - 0.3)
            if st and st[-1].state == LeaStatus.STATE_ENHANCING and \
                    not st[-1].message.startswith('[standalone]') and plan.get(c) == st[-1].global_target_id:
                return c, st[-1].global_target_id
        return None
    assert ros.spin_until(enhancing, 60.0), lt.all_logs(log_dir)
    victim, target = enhancing()
    before = assign.items[-1][1].decision_step
    _, killed = kill(log_dir, f'lea_node_{victim}')
    t_out, out = None, None
    assert ros.spin_until(lambda: assign.first(killed, lambda m: m.decision_step > before
                                               and victim not in rows(m))[0], 10.0), lt.all_logs(log_dir)
    t_out, out = assign.first(killed, lambda m: m.decision_step > before and victim not in rows(m))
    planned_without = t_out - killed
    # The head stops: its state reports no motion from some moment on, soon after the kill.
    ros.spin_for(2.5)
    moving = [s for s, m in heads[victim].items if s >= killed and m.moving]
    stopped = (max(moving) if moving else killed) - killed
    assert [m for s, m in heads[victim].items if s >= killed + 2.0 and m.moving] == []
    respawned = wait_respawned(ros, log_dir, f'lea_node_{victim}', first[f'lea_node_{victim}'], 10.0)
    # The target in a plan made without the victim (t_out on), with another camera on it.
    others = lambda m: victim not in rows(m) and target in rows(m).values()   # noqa: E731
    assert ros.spin_until(lambda: assign.first(t_out, others)[0], 30.0), \
        f'target {target} of {victim} never went to another camera'
    reassigned = assign.first(t_out, others)[0] - killed
    assert ros.spin_until(lambda: assign.first(respawned, lambda m: victim in rows(m))[0], 20.0), \
        lt.node_log(log_dir, 'gpa_node')[-3000:]
    rejoined = assign.first(respawned, lambda m: victim in rows(m))[0] - respawned
    figures.append(f'lea_node_{victim} SIGKILLed while enhancing target {target}: planned '
                   f'without {planned_without:.2f} s after, head still {stopped:.2f} s after, '
                   f'target on another camera {reassigned:.2f} s after; respawned, in the plan '
                   f'again {rejoined:.2f} s after its restart')
    # Targets 2 s; the bounds allow for a loaded 2-core CI machine (the figures say what was measured).
    assert planned_without <= 3.0 and reassigned <= 3.0 and stopped <= 2.0 and rejoined <= 15.0

    # ---- 2. the planner dies and comes back --------------------------------------------------
    ros.spin_until(lambda: seen(targets, truth, time.monotonic() - 5.0), 10.0)
    pairs_before = seen(targets, truth, time.monotonic() - 5.0)
    step_before = assign.items[-1][1].decision_step
    twice = {t for _, t in pairs_before if sum(1 for _, u in pairs_before if u == t) > 1}
    by_truth_before = {t: g for g, t in pairs_before if t not in twice}    # one id each
    assert by_truth_before, f'no target seen under one id before the planner was killed: {sorted(pairs_before)}'
    _, killed = kill(log_dir, 'gpa_node')
    alone = lambda: all(any(m.message.startswith('[standalone]') for m in status[c].since(killed))  # noqa: E731
                        for c in CAMS)
    assert ros.spin_until(alone, STANDALONE_TIMEOUT + 5.0), 'the LEAs did not go on alone'
    went_alone = time.monotonic() - killed
    respawned = wait_respawned(ros, log_dir, 'gpa_node', first['gpa_node'], 10.0)
    # 60 s: a new Python and PyTorch start in about 4 s, but over 30 s were seen on a machine
    # running two test suites at once.
    assert ros.spin_until(lambda: targets.since(respawned), 60.0), lt.node_log(log_dir, 'gpa_node')[-3000:]
    resumed = next(s for s, _ in targets.items if s >= respawned)
    first_step = next(m for s, m in assign.items if s >= respawned).decision_step
    log = lt.node_log(log_dir, 'gpa_node')
    restored = re.search(r'resumed from .*\(ids ([0-9, ]*)\)', log)
    assert restored, log[-3000:]
    assert set(by_truth_before.values()) <= {int(i) for i in restored.group(1).split(',') if i.strip()}, \
        (restored.group(0), sorted(pairs_before))
    assert first_step > step_before, (first_step, step_before)

    def in_common():
        return set(by_truth_before) & {t for _, t in seen(targets, truth, respawned)}
    # The cameras see the targets again one by one. A moving one may stay out of every view for
    # a while: the cameras zoom in on the others, and one sent to its coasting track looks where
    # the track drifted to. The wait ends as soon as every target seen before is seen again.
    ros.spin_until(lambda: in_common() == set(by_truth_before), 30.0)
    pairs_after, common = seen(targets, truth, respawned), in_common()
    assert common, ('none of the targets seen before was seen again', sorted(pairs_before), sorted(pairs_after))
    # Every target seen before and again has its old id, and only that.
    assert all(g == by_truth_before[t] for g, t in pairs_after if t in common), \
        (sorted(pairs_before), sorted(pairs_after))
    leave = lambda: all(any(not m.message.startswith('[standalone]') for m in status[c].since(resumed))  # noqa: E731
                        for c in CAMS)
    assert ros.spin_until(leave, 10.0), 'the LEAs did not follow the restarted planner'
    figures.append(f'gpa_node SIGKILLed: every LEA alone {went_alone:.2f} s after '
                   f'(standalone_timeout {STANDALONE_TIMEOUT} s); respawned, first decision '
                   f'{resumed - respawned:.2f} s after its restart, step {first_step} after '
                   f'{step_before}; {len(common)} of the {len(by_truth_before)} targets seen before seen '
                   f'again (truth), each under its old id {sorted(by_truth_before[t] for t in common)}')

    # ---- 3. the simulator dies and comes back --------------------------------------------------
    step_before = assign.items[-1][1].decision_step
    _, killed = kill(log_dir, 'sim_node')
    respawned = wait_respawned(ros, log_dir, 'sim_node', first['sim_node'], 10.0)
    # Every camera went stale while the simulator was gone; back, they call for a decision.
    every = lambda m: m.decision_step > step_before and set(rows(m)) == set(CAMS)  # noqa: E731
    assert ros.spin_until(lambda: assign.first(respawned, every)[0], 30.0), lt.all_logs(log_dir)
    back = assign.first(respawned, every)[0] - respawned
    kids = lt.children(log_dir)
    assert kids['gpa_node'] != first['gpa_node']             # the one respawned in 2., not again
    assert all(kids[f'lea_node_{c}'] == first[f'lea_node_{c}'] for c in CAMS if c != victim)
    figures.append(f'sim_node SIGKILLed and respawned: a decision over every camera '
                   f'{back:.2f} s after its restart, no other node restarted')
    assert back <= 10.0

    proc.send_signal(signal.SIGINT)
    assert lt.wait_exit(proc, 30.0) == 0, proc.log()
    assert lt.left_running(log_dir) == []
    assert proc.log().count('respawning') == 3
    for f in figures:
        print(f)
