"""Message conversions at sim_node's boundary (no DDS involved): the ptz_common converters on the
world's states and detections, and the simulator's own messages (ptz_sim_node.ros.convert)."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from ptz_common.command import HeadCommand
from ptz_common.head import STATUS_OK
from ptz_common.ros.detection import detections_from_msg
from ptz_common.ros.ptz import (command_from_msg, command_to_msg, joint_state_to_msg,
                                state_from_msg, state_to_msg)
from ptz_sim_node.ros import convert
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World


def test_command_round_trip():
    cmd = HeadCommand(mode=HeadCommand.ABSOLUTE, pan=0.3, tilt=-0.1, zoom=4.0, pan_rate=0.05,
                      tilt_rate=0.02, zoom_rate=0.5, duration=0.0, preset=0)
    assert command_from_msg(command_to_msg(cmd)) == cmd


def test_head_state_is_a_complete_ptz_state():
    w = World(generate('base', 0, 120), seed=0)
    w.command(1, HeadCommand.velocity(pan_rate=0.05, zoom_rate=0.5, duration=2.0))
    w.advance(0.5)
    hs = w.head_state(1)
    spec = w.scenario.cameras[1]
    assert hs.camera_id == 'cam1' and hs.stamp == pytest.approx(0.5) and hs.status == STATUS_OK
    assert hs.status_message == 'simulated' and hs.moving
    assert hs.limits == spec.limits and hs.mount == spec.mount
    assert hs.hfov == pytest.approx(spec.optics.hfov(hs.zoom)) and hs.vfov == pytest.approx(spec.optics.vfov(hs.zoom))
    assert hs.pan_rate == pytest.approx(0.05) and hs.zoom_rate == pytest.approx(0.5)
    msg = state_to_msg(hs)
    assert state_from_msg(msg) == hs
    assert msg.header.frame_id == 'cam1_base' and msg.mount_yaw == pytest.approx(math.pi / 2)
    assert msg.mount_position.z == spec.height and msg.pan_max == spec.pan_limits[1]
    joints = joint_state_to_msg(hs)
    assert list(joints.name) == ['cam1_pan', 'cam1_tilt'] and joints.position[0] == hs.pan


def _old_rays(w, c, d, size):
    """What the pre-ptz_common converter published for one detection: rays through the box
    centre and the bottom centre from the world's own optics (``World.pixel_ray``)."""
    b, e, _, _ = w.pixel_ray(c, d.cx, d.cy, size)
    bottom = d.cy + d.height / 2
    _, _, ground, hits = w.pixel_ray(c, d.cx, bottom, size)
    return float(b), float(e), (tuple(ground[:2]) if bool(hits) and bottom < size[1] - 0.5 else None)


def _scenes():
    """(world, camera) views with several small boxes (the start), and one zoomed view whose
    box is cut by the bottom border (no foot point)."""
    w = World(generate('base', 0, 120), seed=0)
    yield w, 0
    yield w, 1
    pan, tilt = w.pan_tilt_towards(0, w.target_center(2))
    w.command(0, HeadCommand.absolute(pan + 0.01, tilt + 0.03, 8.0))
    w.advance(10.0)
    yield w, 0


@pytest.mark.parametrize('size', [(640, 360), (1920, 1080), (640, 480)])
def test_published_detections_keep_the_old_rays(size):
    grounds = []
    for w, c in _scenes():
        sim = w.detections(c)
        assert sim, 'every test view must hold detections'
        cid = w.camera_ids[c]
        arr = convert.detection_array(w, c, *size, Time(sec=3, nanosec=5))
        assert (arr.camera_id, arr.image_width, arr.image_height) == (cid, *size)
        assert arr.header.frame_id == f'{cid}_optical_frame' and arr.header.stamp.sec == 3
        assert [d.truth_id for d in arr.detections] == [d.truth_id for d in sim]
        sx, sy = size[0] / sim[0].image_width, size[1] / sim[0].image_height
        for s, m, back in zip(sim, arr.detections, detections_from_msg(arr)):
            assert (m.cx, m.cy, m.width, m.height) == pytest.approx(
                (s.cx * sx, s.cy * sy, s.width * sx, s.height * sy))
            assert m.confidence == pytest.approx(s.confidence) and m.truncated == s.truncated
            assert (m.x_offset, m.y_offset, m.area_ratio) == pytest.approx(
                (s.x_offset, s.y_offset, s.area_ratio))
            b, e, ground = _old_rays(w, c, back, size)
            assert (m.bearing, m.elevation) == pytest.approx((b, e), abs=1e-9)
            assert m.has_ground_position == (ground is not None)
            if ground is not None:
                assert (m.ground_position.x, m.ground_position.y) == pytest.approx(ground, abs=1e-6)
            grounds.append(m.has_ground_position)
    assert any(grounds) and not all(grounds), 'both kinds of box must be checked'


def test_ground_point_lies_under_the_target():
    w = World(generate('base', 0, 120), seed=0)
    arr = convert.detection_array(w, 0, 640, 360, Time())
    d0 = arr.detections[0]
    t = next(t for t in w.scenario.targets if t.id == d0.truth_id)
    assert d0.has_ground_position
    assert math.dist((d0.ground_position.x, d0.ground_position.y), t.position) < 0.15 * math.dist(
        t.position, w.scenario.cameras[0].position)


def test_sim_detection_to_detection():
    w = World(generate('base', 0, 120), seed=0)
    s = w.detections(0)[0]
    d = s.to_detection()
    assert (d.class_name, d.confidence, d.cx, d.cy, d.width, d.height, d.truncated, d.truth_id) == \
        (s.class_name, s.confidence, s.cx, s.cy, s.width, s.height, s.truncated, s.truth_id)
    assert (d.image_width, d.image_height) == (s.image_width, s.image_height) and not d.has_ray
    assert (d.x_offset, d.y_offset, d.area_ratio) == pytest.approx((s.x_offset, s.y_offset, s.area_ratio))
    big = s.to_detection((1920, 1080))
    assert (big.cx, big.width, big.image_width) == pytest.approx((3 * s.cx, 3 * s.width, 1920))


def test_truth_metrics_camera_info_and_diagnostics():
    w = World(generate('base', 0, 120), seed=0)
    stamp = Time(sec=3, nanosec=5)
    truth = convert.truth_to_msg(w.truth(), stamp)
    assert len(truth.targets) == 4 and list(truth.camera_ids) == ['cam0', 'cam1', 'cam2']
    metrics = convert.metrics_to_msg(w.metrics(), stamp)
    assert metrics.num_targets == 4 and metrics.header.frame_id == 'world'
    info = convert.camera_info_to_msg(w, 0, 640, 360, stamp)
    assert info.k[0] == pytest.approx(320 / math.tan(math.radians(30))) and info.k[5] == 180.0
    img = convert.image_to_msg(np.zeros((360, 640, 3), np.uint8), 'cam0_optical_frame', stamp)
    assert (img.width, img.height, img.step, len(img.data)) == (640, 360, 1920, 640 * 360 * 3)
    status = convert.camera_status(w.head_state(2))
    assert status.name == 'sim_node: cam2 head' and status.hardware_id == 'cam2'
    sim = convert.simulator_status(w, lockstep=True, rejected=2)
    assert sim.message == 'lock-step' and {kv.key: kv.value for kv in sim.values}['rejected_commands'] == '2'
    assert sim.level == DiagnosticStatus.OK       # no recent rejection
    sim = convert.simulator_status(w, lockstep=False, rejected=3, last_rejected='cam0: mode: 9 is not a mode')
    assert sim.level == DiagnosticStatus.WARN
    assert sim.message == 'real-time; 3 commands rejected, last: cam0: mode: 9 is not a mode'
