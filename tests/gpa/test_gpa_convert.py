"""gpa_node's converters: LeaStatus <-> LeaReport and GlobalTarget(Array) <-> the planner's
targets round-trip every field the message carries; the planner's view of a DetectionArray has
no truth ids and sets bad detections apart; bad messages are refused by field."""
import math

import numpy as np
import pytest
from ptz_interfaces.msg import DetectionArray, GlobalTarget as GlobalTargetMsg, LeaStatus

from ptz_common.assignment import Assignment, AssignmentSet
from ptz_common.ros import MessageError
from ptz_common.ros.detection import detections_to_msg
from ptz_gpa_node.observation import LEA_DONE, GlobalTarget, LeaReport, Sighting
from ptz_gpa_node.ros import convert as rc

from gpa.gpa_inputs import frame


def test_lea_report_round_trip_and_bad_status():
    r = LeaReport(state=LEA_DONE, target_id=4, decision_step=7, confidence=0.875,
                  best_confidence=0.9375, steps=12, stamp=5.5)
    m = rc.lea_report_to_msg(r, 'cam1')
    assert m.camera_id == 'cam1' and m.state == LeaStatus.STATE_DONE
    assert rc.lea_report_from_msg(m) == r
    with pytest.raises(MessageError, match='state 9'):
        rc.lea_report_from_msg(LeaStatus(state=9))
    with pytest.raises(MessageError, match='confidence'):
        rc.lea_report_from_msg(LeaStatus(confidence=math.nan))


def target(tid, known=True):
    f = np.arange(1, 5, dtype=np.float32)
    return GlobalTarget(
        id=tid, class_name='vehicle', position_known=known,
        position=(12.5, -3.0) if known else (0.0, 0.0), velocity=(1.5, 0.25) if known else (0.0, 0.0),
        feature=f / np.linalg.norm(f),
        sightings=(Sighting('cam0', 0.5, 0.1, -0.05), Sighting('cam2', 0.75, 1.0, -0.02)),
        initial_confidence=0.25, best_confidence=0.875, enhanced=True, last_seen=3.25)


def test_global_targets_round_trip_with_observing_and_assigned_cameras():
    targets = [target(3), target(8, known=False)]
    s = AssignmentSet(decision_step=2, target_ids=(3, 8), assignments=(
        Assignment('cam0', 3), Assignment('cam1', 3), Assignment('cam2', 8), Assignment('cam3')))
    msg = rc.global_targets_to_msg(targets, s, stamp=4.0)
    m0, m1 = msg.targets
    assert msg.header.frame_id == 'world' and m0.position_known and not m1.position_known
    assert list(m0.observing_cameras) == ['cam0', 'cam2']
    assert list(m0.camera_confidences) == pytest.approx([0.5, 0.75])
    assert list(m0.assigned_cameras) == ['cam0', 'cam1'] and list(m1.assigned_cameras) == ['cam2']
    back, assigned, stamp = rc.global_targets_from_msg(msg)
    assert stamp == 4.0 and assigned == {3: ('cam0', 'cam1'), 8: ('cam2',)}
    for t, b in zip(targets, back):
        for f in ('id', 'class_name', 'position_known', 'position', 'velocity', 'initial_confidence',
                  'best_confidence', 'enhanced', 'last_seen', 'observing_cameras'):
            assert getattr(b, f) == pytest.approx(getattr(t, f)), f
        assert np.allclose(b.feature, t.feature)
        assert [s.confidence for s in b.sightings] == pytest.approx([s.confidence for s in t.sightings])
        assert all(math.isnan(s.bearing) for s in b.sightings)   # the message has no rays
    # No assignments: nobody assigned.
    assert not rc.global_targets_to_msg(targets, None, 0.0).targets[0].assigned_cameras


def test_global_target_bad_messages():
    with pytest.raises(MessageError, match='parallel'):
        rc.global_target_from_msg(GlobalTargetMsg(observing_cameras=['cam0'], camera_confidences=[]))
    m = GlobalTargetMsg(position_known=True)
    m.position.x = math.nan
    with pytest.raises(MessageError, match='position.x is not finite'):
        rc.global_target_from_msg(m)


def test_planner_detections_have_no_truth_and_bad_ones_apart():
    dets = frame('cam0', truth_id=5) + frame('cam1', truth_id=6)
    msg = detections_to_msg(dets, 'cam0', 640, 360)
    assert msg.detections[0].truth_id == 5
    msg.detections[1].cx = math.nan
    good, errors = rc.planner_detections_from_msg(msg)
    assert len(good) == 1 and good[0].truth_id == -1
    assert np.allclose(good[0].feature, dets[0].feature) and good[0].ground == pytest.approx(dets[0].ground)
    assert len(errors) == 1 and errors[0].startswith('detection 1:') and 'cx is not finite' in errors[0]
    empty = DetectionArray(camera_id='cam0', image_width=0, image_height=0)
    assert rc.planner_detections_from_msg(empty) == ([], [])
