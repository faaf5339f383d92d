"""ptz_common.ros: symmetric converters round-trip every field the cores use."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import Vector3
from ptz_interfaces.msg import Assignment as AssignmentMsg, Detection as DetectionMsg, PtzState

from ptz_common.assignment import Assignment, AssignmentSet
from ptz_common.command import HeadCommand
from ptz_common.detection import Detection
from ptz_common.head import STATUS_STALE, HeadState
from ptz_common.ros import MessageError
from ptz_common.ros import assignment as ra
from ptz_common.ros import detection as rd
from ptz_common.ros import ptz as rp


def test_command_round_trip():
    cmd = HeadCommand(mode=4, pan=0.1, tilt=-0.2, zoom=3.0, pan_rate=0.01, tilt_rate=0.02,
                      zoom_rate=0.5, duration=1.5, preset=7, stamp=12.25)
    assert rp.command_from_msg(rp.command_to_msg(cmd)) == cmd


def test_state_round_trip_and_frame():
    s = HeadState(pan=0.3, tilt=-0.1, zoom=4.0, pan_rate=0.01, hfov=0.3, vfov=0.17, moving=True,
                  pan_min=-2.0, mount_x=1.0, mount_y=2.0, mount_z=7.0, mount_yaw=0.5,
                  camera_id='cam2', stamp=3.5, status=STATUS_STALE, status_message='old')
    msg = rp.state_to_msg(s)
    assert isinstance(msg, PtzState) and msg.header.frame_id == 'cam2_base'
    assert rp.state_from_msg(msg) == s


def test_joint_state_round_trip():
    s = HeadState(pan=0.3, tilt=-0.1, pan_rate=0.02, tilt_rate=-0.01, camera_id='cam1', stamp=2.0)
    j = rp.joint_state_to_msg(s)
    assert list(j.name) == ['cam1_pan', 'cam1_tilt']
    assert rp.joint_state_from_msg(j) == HeadState(pan=0.3, tilt=-0.1, pan_rate=0.02,
                                                   tilt_rate=-0.01, camera_id='cam1', stamp=2.0)
    j.name = ['x']
    with pytest.raises(MessageError, match='JointState'):
        rp.joint_state_from_msg(j)


def test_stamps():
    assert rp.stamp_to_sec(rp.sec_to_stamp(1.5)) == 1.5
    assert rp.sec_to_stamp(math.nan).sec == 0 and rp.sec_to_stamp(-3).sec == 0


def test_detection_round_trip():
    d = Detection('vehicle', 0.75, 100.0, 50.0, 20.0, 10.0, 640, 360, truncated=True, truth_id=3,
                  track_id=9, feature=np.array([0.6, 0.8], dtype=np.float32), bearing=0.25,
                  elevation=-0.05, ground=(10.0, 2.0, 0.0))
    arr = rd.detections_to_msg([d], 'cam0', 640, 360)
    m = arr.detections[0]
    assert m.x_offset == pytest.approx(d.x_offset) and m.area_ratio == pytest.approx(d.area_ratio)
    (back,) = rd.detections_from_msg(arr)
    assert np.array_equal(back.feature, d.feature)
    for f in ('class_name', 'cx', 'cy', 'width', 'height', 'truncated', 'truth_id', 'track_id',
              'bearing', 'elevation', 'ground', 'image_width', 'image_height'):
        assert getattr(back, f) == pytest.approx(getattr(d, f)), f
    assert back.confidence == pytest.approx(0.75)


def test_detection_without_ray_and_bad_detections():
    d = Detection('person', 0.5, 10, 10, 2, 2, 64, 36)
    back = rd.detection_from_msg(rd.detection_to_msg(d), 64, 36)
    assert math.isnan(back.bearing) and back.ground is None and back.feature is None
    with pytest.raises(MessageError, match='cx is not finite'):
        rd.detection_from_msg(DetectionMsg(cx=math.nan), 64, 36)
    with pytest.raises(MessageError, match='feature'):
        rd.detection_from_msg(DetectionMsg(feature=[math.nan]), 64, 36)
    arr = rd.detections_to_msg([d], 'cam0', 64, 36)
    arr.image_width = 0
    with pytest.raises(MessageError, match='image_width'):
        rd.detections_from_msg(arr)


def test_assignment_round_trip_and_unknown_position():
    a = Assignment('cam1', 4, feature=np.array([1.0, 0.0], dtype=np.float32), bearing=0.5,
                   elevation=-0.1, world_position=(10.0, 5.0, 0.0), probabilities=(0.25, 0.75),
                   locked=True, class_name='vehicle', distance=5.0, velocity=(3.0, -1.5))
    s = AssignmentSet(decision_step=3, target_ids=(4, 5), assignments=(a, Assignment('cam2')),
                      stamp=1.25)
    msg = ra.assignments_to_msg(s)
    m = msg.assignments[0]
    assert m.has_bearing and m.position_known and m.distance == 5.0 and m.class_name == 'vehicle'
    assert not msg.assignments[1].has_bearing and not msg.assignments[1].position_known
    back = ra.assignments_from_msg(msg)
    assert back.decision_step == 3 and back.target_ids == (4, 5) and back.stamp == 1.25
    b = back.for_camera('cam1')[0]
    assert (b.target_id, b.bearing, b.world_position, b.locked) == (4, 0.5, (10.0, 5.0, 0.0), True)
    assert (b.class_name, b.distance) == ('vehicle', 5.0) and b.position_known
    assert b.velocity == (3.0, -1.5) and (m.world_velocity.x, m.world_velocity.y) == (3.0, -1.5)
    assert b.probabilities == pytest.approx((0.25, 0.75))
    assert np.array_equal(b.feature, a.feature)
    idle = back.for_camera('cam2')[0]
    assert idle.idle and not idle.has_bearing and idle.world_position is None
    assert math.isnan(idle.distance) and idle.class_name == ''
    assert b.distance_from((7.0, 1.0, 6.0)) == pytest.approx(5.0)
    with pytest.raises(MessageError, match='bearing is not finite'):
        ra.assignment_from_msg(AssignmentMsg(bearing=math.inf))
    with pytest.raises(MessageError, match='distance'):
        ra.assignment_from_msg(AssignmentMsg(position_known=True, distance=-1.0))
    with pytest.raises(MessageError, match='world_velocity.y is not finite'):
        ra.assignment_from_msg(AssignmentMsg(position_known=True, world_velocity=Vector3(y=math.nan)))
    with pytest.raises(MessageError, match='velocity is not finite'):
        ra.assignment_to_msg(Assignment('cam0', 1, world_position=(1.0, 2.0, 0.0), distance=2.0,
                                        velocity=(math.inf, 0.0)))
    with pytest.raises(MessageError, match='distance'):   # a position needs its distance
        ra.assignment_to_msg(Assignment('cam0', 1, world_position=(1.0, 2.0, 0.0)))


def test_assignment_flags_not_zero_fields_say_what_is_known():
    """A target exactly on the world origin, or straight east at elevation 0, is a real
    position and bearing: the flags say so, not the values."""
    a = Assignment('cam0', 2, bearing=0.0, elevation=0.0, world_position=(0.0, 0.0, 0.0),
                   distance=0.0)
    b = ra.assignment_from_msg(ra.assignment_to_msg(a))
    assert b.has_bearing and (b.bearing, b.elevation) == (0.0, 0.0)
    assert b.world_position == (0.0, 0.0, 0.0) and b.distance == 0.0
    # Bearing known, position not (a sighting ray without a foot point).
    c = ra.assignment_from_msg(ra.assignment_to_msg(Assignment('cam0', 2, bearing=1.0,
                                                               elevation=-0.2)))
    assert c.has_bearing and not c.position_known and math.isnan(c.distance)
    # Fields a flag marks invalid are ignored.
    d = ra.assignment_from_msg(AssignmentMsg(global_target_id=3, bearing=0.4, distance=9.0))
    assert not d.has_bearing and math.isnan(d.distance) and d.world_position is None
    # A velocity without a position is not a velocity of anything known.
    e = ra.assignment_from_msg(AssignmentMsg(global_target_id=3, world_velocity=Vector3(x=2.0)))
    assert e.velocity == (0.0, 0.0)
