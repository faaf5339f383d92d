"""make_assignments: the planner's choice becomes each camera's task (feature, bearing from that
camera's mount, position, probabilities), and a busy LEA's task is repeated, locked, so that the
runtime keeps it (paper figure 4)."""
import math

import numpy as np
import pytest

from ptz_common.assignment import NO_TARGET
from ptz_common.head import HeadState
from ptz_gpa_node.assignments import CLASS_HEIGHT, make_assignments
from ptz_gpa_node.observation import (LEA_DONE, LEA_ENHANCING, LEA_IDLE, LEA_SEARCHING,
                                      CameraObservation, GlobalTarget, LeaReport, PlannerInput,
                                      Sighting)


def cam(cid, x, y=0.0, z=6.0, state=LEA_IDLE, target=-1):
    head = HeadState(mount_x=x, mount_y=y, mount_z=z, mount_yaw=math.pi / 2, camera_id=cid)
    return CameraObservation(camera_id=cid, head=head, lea=LeaReport(state=state, target_id=target))


def target(tid, pos=None, cls='person', sightings=()):
    feat = np.full(8, tid + 1.0) / math.sqrt(8 * (tid + 1.0) ** 2)
    return GlobalTarget(id=tid, class_name=cls, position_known=pos is not None,
                        position=pos or (0.0, 0.0), feature=feat, sightings=sightings)


def test_bearing_and_elevation_from_each_mount_to_the_box_centre():
    inp = PlannerInput(stamp=3.0, cameras=(cam('cam0', 0.0), cam('cam1', 100.0)))
    t = target(7, (30.0, 40.0))
    a = make_assignments(inp, [t], {'cam0': 7, 'cam1': 7}, decision_step=4)
    assert a.decision_step == 4 and a.target_ids == (7,) and a.stamp == 3.0
    a0, a1 = a.for_camera('cam0')[0], a.for_camera('cam1')[0]
    z = CLASS_HEIGHT['person'] / 2
    assert a0.bearing == pytest.approx(math.atan2(40, 30))
    assert a1.bearing == pytest.approx(math.atan2(40, -70))
    assert a0.elevation == pytest.approx(math.atan2(z - 6.0, 50.0))
    assert a1.elevation == pytest.approx(math.atan2(z - 6.0, math.hypot(70, 40)))
    assert a0.world_position == (30.0, 40.0, 0.0)
    assert a0.distance_from(inp.cameras[0].head.mount_position) == pytest.approx(50.0)
    # The distance travels with the assignment: from each camera's own mount.
    assert a0.distance == pytest.approx(50.0) and a1.distance == pytest.approx(math.hypot(70, 40))
    assert a0.class_name == a1.class_name == 'person' and a0.position_known
    assert a0.feature is t.feature and not a0.locked and not a0.idle


def test_unknown_position_uses_this_cameras_sighting_else_nan():
    s = Sighting(camera_id='cam1', confidence=0.5, bearing=1.2, elevation=-0.1)
    inp = PlannerInput(stamp=0.0, cameras=(cam('cam0', 0.0), cam('cam1', 100.0)))
    a = make_assignments(inp, [target(2, None, sightings=(s,))], {'cam0': 2, 'cam1': 2}, 1)
    a0, a1 = a.for_camera('cam0')[0], a.for_camera('cam1')[0]
    assert (a1.bearing, a1.elevation) == (1.2, -0.1) and a1.world_position is None
    assert not a0.has_bearing and a0.world_position is None   # cam0 never saw it: search there
    assert math.isnan(a0.distance) and math.isnan(a1.distance) and a1.class_name == 'person'


def test_missing_choice_is_idle_and_probabilities_are_rows_per_camera():
    inp = PlannerInput(stamp=0.0, cameras=(cam('cam0', 0.0), cam('cam1', 100.0)))
    ts = [target(1, (0, 50)), target(5, (90, 60))]
    p = np.array([[0.7, 0.3], [0.2, 0.8]])
    a = make_assignments(inp, ts, {'cam0': 5}, 2, probabilities=p)
    assert a.target_ids == (1, 5)
    assert a.for_camera('cam0')[0].target_id == 5
    assert a.for_camera('cam1')[0].idle and a.for_camera('cam1')[0].target_id == NO_TARGET
    assert a.for_camera('cam0')[0].probabilities == (0.7, 0.3)
    assert a.for_camera('cam1')[0].probabilities == (0.2, 0.8)
    b = make_assignments(inp, ts, {'cam0': 5}, 2, probabilities={'cam1': [0.1, 0.9]})
    assert b.for_camera('cam0')[0].probabilities == () and b.for_camera('cam1')[0].probabilities == (0.1, 0.9)


def test_busy_lea_repeats_its_task_locked_whatever_was_chosen():
    inp = PlannerInput(stamp=0.0, cameras=(cam('cam0', 0.0, state=LEA_ENHANCING, target=1),
                                           cam('cam1', 100.0, state=LEA_SEARCHING, target=9),
                                           cam('cam2', 200.0, state=LEA_DONE, target=5)))
    ts = [target(1, (0, 50)), target(5, (90, 60))]
    a = make_assignments(inp, ts, {'cam0': 5, 'cam1': NO_TARGET, 'cam2': 5}, 3)
    a0, a1, a2 = (a.for_camera(c)[0] for c in ('cam0', 'cam1', 'cam2'))
    assert a0.locked and a0.target_id == 1 and a0.world_position == (0.0, 50.0, 0.0)
    # The tracker has lost target 9: the repeat still names it, and stays locked.
    assert a1.locked and a1.target_id == 9 and not a1.has_bearing
    # DONE is not busy: the planner's choice applies (a new task, even on the same target).
    assert not a2.locked and a2.target_id == 5


def test_busy_without_a_global_target_is_not_locked():
    # Standalone mode: busy with NO_ID; the planner's message ends it, its choice applies.
    inp = PlannerInput(stamp=0.0, cameras=(cam('cam0', 0.0, state=LEA_ENHANCING, target=-1),))
    a = make_assignments(inp, [target(1, (0, 50))], {'cam0': 1}, 1)
    assert not a.assignments[0].locked and a.assignments[0].target_id == 1


@pytest.mark.parametrize('kwargs, match', [
    (dict(choice={'cam9': 1}), 'unknown cameras'),
    (dict(choice={'cam0': 4}), 'not among'),
    (dict(probabilities=[[0.5, 0.5], [0.5, 0.5]]), '2 rows for 1 cameras'),
    (dict(probabilities=[[0.5, 0.5, 0.0]]), 'columns'),
    (dict(probabilities={'cam3': [1.0, 0.0]}), 'unknown cameras'),
    (dict(targets=[target(1, (0, 1)), target(1, (0, 2))]), 'twice'),
])
def test_bad_input_is_refused(kwargs, match):
    inp = PlannerInput(stamp=0.0, cameras=(cam('cam0', 0.0),))
    args = dict(targets=[target(1, (0, 50)), target(2, (5, 50))], choice={'cam0': 1},
                probabilities=None)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        make_assignments(inp, args['targets'], args['choice'], 1, args['probabilities'])
