"""gpa_node as an installed executable, fed synthetic PtzState / DetectionArray / LeaStatus for
three cameras (one person in front of each, tests/gpa/gpa_inputs.py) over topics: it assigns
every camera an existing target and publishes the fused targets, re-sends the standing decision,
decides again when a working LEA finishes (the busy ones locked), plans without a camera whose
topics stop; bad input is a WARN on /diagnostics and the node goes on deciding; bad parameters
and weights stop it with one clear line."""
import math

import pytest

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from ptz_interfaces.msg import AssignmentArray, DetectionArray, GlobalTargetArray, LeaStatus, PtzState

from ptz_common.ros.detection import detections_to_msg
from ptz_common.ros.ptz import sec_to_stamp, state_to_msg
from ptz_gpa_node.observation import LEA_DONE, LEA_ENHANCING, LeaReport
from ptz_gpa_node.ros.convert import lea_report_to_msg

from gpa.gpa_inputs import CAMERAS, TARGETS, detection, frame, head, pair_weights, weights


class Cameras:
    """The three cameras' publishers, as sim/driver and lea_node would publish."""

    def __init__(self, ros):
        self.ros = ros
        n = ros.node
        self.pubs = {c: (n.create_publisher(PtzState, f'/{c}/ptz/state', 10),
                         n.create_publisher(DetectionArray, f'/{c}/detections', 10),
                         n.create_publisher(LeaStatus, f'/{c}/lea/status', 10)) for c in CAMERAS}
        self.leas = {c: LeaReport() for c in CAMERAS}   # what each LEA reports

    def now(self) -> float:
        return self.ros.node.get_clock().now().nanoseconds * 1e-9

    def wait_for_node(self, timeout=60.0):
        for pubs in self.pubs.values():
            for p in pubs:
                self.ros.wait_for_subscribers(p, timeout=timeout)

    def publish(self, cams=tuple(CAMERAS)):
        now = self.now()
        for c in cams:
            state, dets, lea = self.pubs[c]
            state.publish(state_to_msg(head(c, now)))
            msg = detections_to_msg(frame(c), c, 640, 360)
            msg.header.stamp = sec_to_stamp(now)
            dets.publish(msg)
            report = self.leas[c]
            lea.publish(lea_report_to_msg(LeaReport(state=report.state, target_id=report.target_id,
                                                    decision_step=report.decision_step,
                                                    confidence=report.confidence, stamp=now), c))

    def run_until(self, predicate, timeout, cams=tuple(CAMERAS), period=0.2):
        """Publish every ``period`` until ``predicate()``; False on timeout."""
        steps = int(timeout / period)
        for _ in range(steps):
            self.publish(cams)
            if self.ros.spin_until(predicate, period):
                return True
        return bool(predicate())


def decisions(msgs):
    return sorted({m.decision_step for m in msgs})


def planner_status(diags):
    return [s for d in diags for s in d.status if s.name.endswith(': planner')]


def start(launch, ros, tmp_path, **params):
    proc = launch('ptz_gpa_node', 'gpa_node',
                  params={'weights': weights(tmp_path / 'gpa.pt'), **params})
    cams = Cameras(ros)
    cams.wait_for_node()
    return proc, cams


def work_on(cams, decision, state=LEA_ENHANCING):
    """Each LEA reports working on its row of ``decision``."""
    for a in decision.assignments:
        cams.leas[a.camera_id] = LeaReport(state=state, target_id=a.global_target_id,
                                           decision_step=decision.decision_step, confidence=0.5)


def test_assigns_every_camera_republishes_and_follows_finished_and_stale_cameras(ros, launch, tmp_path):
    proc, cams = start(launch, ros, tmp_path, stale_timeout=1.5, republish_period=0.5)
    assigned = ros.collect(AssignmentArray, '/gpa/assignments')
    targets = ros.collect(GlobalTargetArray, '/gpa/targets')
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    assert cams.run_until(lambda: assigned and targets, 30.0), proc.log()
    first = assigned[0]
    assert first.decision_step == 1 and len(first.target_ids) == 3
    assert [a.camera_id for a in first.assignments] == list(CAMERAS)
    for a in first.assignments:
        assert a.global_target_id in first.target_ids and not a.locked
        assert a.class_name == 'person' and a.has_bearing and a.position_known and a.distance > 0
        assert len(a.feature) == 128 and len(a.probabilities) == 3
    fused = targets[0].targets
    assert sorted(t.id for t in fused) == sorted(first.target_ids)
    for t in fused:
        assert t.position_known and len(t.observing_cameras) == 1
        assert len(t.camera_confidences) == 1 and abs(t.camera_confidences[0] - 0.6) < 1e-6
    # Each person is where its camera sees it (the tracker's foot point, within a metre or so).
    seen = {t.observing_cameras[0]: (t.position.x, t.position.y) for t in fused}
    assert seen.keys() == set(CAMERAS)
    for c, xy in seen.items():
        assert math.dist(xy, TARGETS[c]) < 3.0, (c, xy)
    assert sorted(c for t in fused for c in t.assigned_cameras) == list(CAMERAS)

    # The LEAs work on their tasks: no new decision, the standing one is re-sent.
    work_on(cams, first)
    cams.run_until(lambda: False, 1.6)
    assert decisions(assigned) == [1] and len(assigned) >= 3, len(assigned)

    # cam1's LEA finishes: a new decision, cam0 and cam2 keep their tasks (locked).
    cams.leas['cam1'] = LeaReport(state=LEA_DONE, target_id=cams.leas['cam1'].target_id,
                                  decision_step=1, confidence=0.95)
    assert cams.run_until(lambda: 2 in decisions(assigned), 10.0), proc.log()
    second = next(m for m in assigned if m.decision_step == 2)
    rows = {a.camera_id: a for a in second.assignments}
    assert rows['cam0'].locked and rows['cam2'].locked and not rows['cam1'].locked
    assert rows['cam0'].global_target_id == first.assignments[0].global_target_id
    assert proc.wait_for_log('cam1 finished', 5.0), proc.log()

    # cam2 goes silent: after stale_timeout the planner decides without it.
    assert cams.run_until(lambda: any(len(m.assignments) == 2 for m in assigned), 10.0,
                          cams=('cam0', 'cam1')), proc.log()
    last = next(m for m in assigned if len(m.assignments) == 2)
    assert [a.camera_id for a in last.assignments] == ['cam0', 'cam1']
    assert cams.run_until(lambda: any(s.level == DiagnosticStatus.WARN and 'stale: cam2' in s.message
                                      for s in planner_status(diags)), 5.0, cams=('cam0', 'cam1'))
    assert proc.alive() and 'Traceback' not in proc.log()


def test_joint_decoding_gives_each_camera_its_own_target(ros, launch, tmp_path):
    # decode: joint reaches the planner: three free cameras, three targets, three targets taken.
    proc, cams = start(launch, ros, tmp_path, decode='joint')
    assigned = ros.collect(AssignmentArray, '/gpa/assignments')
    assert cams.run_until(lambda: assigned, 30.0), proc.log()
    ids = [a.global_target_id for a in assigned[0].assignments]
    assert len(ids) == 3 and len(set(ids)) == 3, ids
    assert proc.alive() and 'Traceback' not in proc.log()


def test_pair_head_weights_run_in_the_node_each_camera_its_own_target(ros, launch, tmp_path):
    # A pair-head weights file (arch 'pair') is decoded jointly with a stay choice whatever
    # `decode` says; its stay score set very low, each of the three cameras takes a target.
    proc, cams = start(launch, ros, tmp_path, weights=pair_weights(tmp_path / 'pair.pt'))
    assigned = ros.collect(AssignmentArray, '/gpa/assignments')
    assert cams.run_until(lambda: assigned, 30.0), proc.log()
    ids = [a.global_target_id for a in assigned[0].assignments]
    assert len(ids) == 3 and len(set(ids)) == 3, ids
    assert proc.alive() and 'Traceback' not in proc.log()


def test_bad_input_is_a_warning_and_the_node_keeps_deciding(ros, launch, tmp_path):
    proc, cams = start(launch, ros, tmp_path)
    assigned = ros.collect(AssignmentArray, '/gpa/assignments')
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    assert cams.run_until(lambda: assigned, 30.0), proc.log()
    first = assigned[0]
    work_on(cams, first)
    # Only what the node says once every camera is live: a status published before the first
    # camera message arrived (a loaded machine) says "0/3 cameras live" and is right to.
    del diags[:]
    assert cams.run_until(lambda: len(planner_status(diags)) >= 2, 5.0), proc.log()
    assert planner_status(diags)[-1].level == DiagnosticStatus.OK, \
        [s.message for s in planner_status(diags)]

    now = cams.now()
    bad_nan = detections_to_msg(frame('cam0'), 'cam0', 640, 360)
    bad_nan.header.stamp = sec_to_stamp(now)
    bad_nan.detections[0].cx = math.nan                       # NaN in a detection
    unknown = detections_to_msg(frame('cam1'), 'cam9', 640, 360)
    unknown.header.stamp = sec_to_stamp(now)                  # an unknown camera id
    short = detections_to_msg([detection('cam2', (160.0, 90.0), 2, dim=64)], 'cam2', 640, 360)
    short.header.stamp = sec_to_stamp(now + 0.01)             # a 64-long feature, 128 expected
    old = detections_to_msg(frame('cam0'), 'cam0', 640, 360)
    old.header.stamp = sec_to_stamp(now - 0.5)                # out of order after bad_nan
    nonsense = LeaStatus(camera_id='cam1', state=42)
    nonsense.header.stamp = sec_to_stamp(now)
    cams.pubs['cam0'][1].publish(bad_nan)
    cams.pubs['cam1'][1].publish(unknown)
    cams.pubs['cam2'][1].publish(short)
    cams.pubs['cam0'][1].publish(old)
    cams.pubs['cam1'][2].publish(nonsense)

    def warned():
        for s in planner_status(diags):
            values = {kv.key: kv.value for kv in s.values}
            if s.level == DiagnosticStatus.WARN and all(
                    int(values.get(f'bad_{k}', 0)) >= 1
                    for k in ('invalid_value', 'unknown_camera', 'feature_length', 'stamp')):
                return values
        return None
    assert ros.spin_until(lambda: warned() is not None, 5.0), \
        [(s.level, s.message) for s in planner_status(diags)][-3:]
    values = warned()
    assert int(values['bad_invalid_value']) >= 2        # the NaN box and the LEA state 42
    assert proc.wait_for_log("says camera_id 'cam9'", 5.0) and 'bad input' in proc.log()

    # Still planning: cam0's LEA finishes, a new decision follows.
    cams.leas['cam0'] = LeaReport(state=LEA_DONE, target_id=first.assignments[0].global_target_id,
                                  decision_step=1, confidence=0.95)
    assert cams.run_until(lambda: 2 in decisions(assigned), 10.0), proc.log()
    assert proc.alive() and 'Traceback' not in proc.log()


@pytest.mark.slow
def test_bad_parameters_and_weights_fail_clearly(launch, tmp_path):
    text = tmp_path / 'notes.pt'
    text.write_text('these are not weights')
    good = weights(tmp_path / 'gpa.pt')
    cases = [({'weights': str(tmp_path / 'missing.pt')}, 'does not exist'),
             ({'weights': str(text)}, 'not a GPA weights file'),
             ({'weights': good, 'stale_timeout': -1.0}, 'stale_timeout must be a finite number > 0'),
             ({'weights': good, 'camera_ids': 'cam0'}, 'parameter camera_ids: expected a list'),
             ({'weights': good, 'camera_ids': ['cam0', 'cam0']}, 'repeat a camera'),
             ({'weights': good, 'camera_ids': []}, 'camera_ids must name at least one camera')]
    procs = [launch('ptz_gpa_node', 'gpa_node', params=p, name=f'bad{k}') for k, (p, _) in enumerate(cases)]
    for proc, (params, text_) in zip(procs, cases):
        assert proc.popen.wait(timeout=90) == 2, (params, proc.log())
        log = proc.log()
        assert 'gpa_node: error:' in log and text_ in log, (params, log)
        assert 'Traceback' not in log, log
