"""Message conversions at sim_node's boundary (no DDS involved)."""
import math

import pytest

from ptz_sim_node import convert
from ptz_sim_node.head import HeadCommand
from ptz_sim_node.scenario import generate
from ptz_sim_node.world import World
from builtin_interfaces.msg import Time


def test_command_round_trip():
    cmd = HeadCommand(mode=HeadCommand.ABSOLUTE, pan=0.3, tilt=-0.1, zoom=4.0, pan_rate=0.05,
                      tilt_rate=0.02, zoom_rate=0.5, duration=0.0, preset=0)
    assert convert.command_from_msg(convert.command_to_msg(cmd)) == cmd


def test_state_detections_truth_and_camera_info():
    w = World(generate('base', 0, 120), seed=0)
    stamp = Time(sec=3, nanosec=5)
    msg = convert.state_to_msg(w, 1, stamp)
    assert convert.state_from_msg(msg) == w.head_state(1)
    assert msg.header.frame_id == 'cam1_base' and msg.mount_yaw == pytest.approx(math.pi / 2)
    dets = w.detections(0)
    arr = convert.detections_to_msg(w, 0, dets, stamp)
    assert [d.truth_id for d in arr.detections] == [d.truth_id for d in dets]
    back = convert.detection_from_msg(arr.detections[0], arr.image_width, arr.image_height)
    assert back.cx == pytest.approx(dets[0].cx) and back.confidence == pytest.approx(dets[0].confidence, rel=1e-6)
    d0 = arr.detections[0]
    t = next(t for t in w.scenario.targets if t.id == d0.truth_id)
    assert d0.has_ground_position
    assert math.dist((d0.ground_position.x, d0.ground_position.y), t.position) < 0.15 * math.dist(
        t.position, w.scenario.cameras[0].position)
    big = convert.detections_to_msg(w, 0, dets, stamp, (1920, 1080))
    assert big.detections[0].cx == pytest.approx(3 * d0.cx) and big.detections[0].bearing == pytest.approx(d0.bearing)
    truth = convert.truth_to_msg(w.truth(), stamp)
    assert len(truth.targets) == 4 and list(truth.camera_ids) == ['cam0', 'cam1', 'cam2']
    info = convert.camera_info_to_msg(w, 0, 640, 360, stamp)
    assert info.k[0] == pytest.approx(320 / math.tan(math.radians(30))) and info.k[5] == 180.0
