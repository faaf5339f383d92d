"""lea_node's parameter file documents exactly its config fields with the same defaults, and
the message conversions are symmetric and reject bad messages with clear errors."""
import math
from dataclasses import MISSING, fields

import numpy as np
import pytest
import yaml

from harness import INSTALL, ROOT
from ptz_interfaces.msg import Assignment
from sensor_msgs.msg import Image

from ptz_lea_node import msg_convert as mc
from ptz_lea_node.detection import Detection
from ptz_lea_node.executor import HeadRequest
from ptz_lea_node.lea_node import LeaNodeConfig
from ptz_lea_node.task import TaskSpec
from ptz_lea_node.view_geometry import HeadView

CONFIG = ROOT / 'src' / 'ptz_lea_node' / 'config' / 'lea_node.yaml'


def test_yaml_documents_every_parameter_with_its_default():
    params = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    defaults = {f.name: (f.default_factory() if f.default is MISSING else f.default)
                for f in fields(LeaNodeConfig)}
    assert set(params) == set(defaults)
    for name, value in defaults.items():
        assert params[name] == value, name
    text = CONFIG.read_text()
    for name in defaults:  # every parameter line carries a comment
        line = next(l for l in text.splitlines() if l.strip().startswith(name + ':'))
        assert '#' in line, name
    assert (INSTALL / 'ptz_lea_node' / 'share' / 'ptz_lea_node' / 'config' / 'lea_node.yaml').exists()


def test_detection_round_trip():
    d = Detection('vehicle', 0.61, cx=320.5, cy=100.25, width=40, height=20, image_width=640,
                  image_height=360, truncated=True, truth_id=4, track_id=9,
                  feature=np.linspace(-1, 1, 16).astype(np.float32), bearing=0.3, elevation=-0.05,
                  ground=(12.0, 40.0, 0.0))
    m = mc.detections_to_msg([d], 'cam0', 640, 360)
    assert m.detections[0].x_offset == pytest.approx(d.x_offset)
    (back,) = mc.detections_from_msg(m)
    for name in ('class_name', 'cx', 'cy', 'width', 'height', 'truncated', 'truth_id', 'track_id',
                 'bearing', 'elevation', 'ground'):
        assert getattr(back, name) == pytest.approx(getattr(d, name)), name
    assert back.confidence == pytest.approx(d.confidence, abs=1e-6)
    assert np.allclose(back.feature, d.feature)
    bare = mc.detections_from_msg(mc.detections_to_msg([d.with_(bearing=math.nan, elevation=math.nan,
                                                               feature=None, ground=None)],
                                                       'cam0', 640, 360))[0]
    assert math.isnan(bare.bearing) and bare.feature is None and bare.ground is None
    m.image_width = 0
    with pytest.raises(mc.MessageError, match='image_width'):
        mc.detections_from_msg(m)


def test_head_round_trip_and_errors():
    h = HeadView(pan=0.2, tilt=-0.1, zoom=3.0, hfov=0.4, vfov=0.23, mount_yaw=1.5,
                 mount_position=(1.0, 2.0, 6.0), pan_limits=(-3.0, 3.0), tilt_limits=(-0.6, 0.6),
                 zoom_limits=(1.0, 30.0), max_pan_rate=0.17, max_tilt_rate=0.17, moving=True)
    assert mc.head_from_msg(mc.head_to_msg(h, 'cam0')) == h
    bad = mc.head_to_msg(h)
    bad.hfov = 0.0
    with pytest.raises(mc.MessageError, match='fov'):
        mc.head_from_msg(bad)
    bad = mc.head_to_msg(h)
    bad.pan = float('nan')
    with pytest.raises(mc.MessageError, match='pan'):
        mc.head_from_msg(bad)


def test_assignment_to_spec():
    head = HeadView(pan=0, tilt=0, zoom=1, hfov=1, vfov=0.6, mount_position=(10.0, 0.0, 6.0))
    a = Assignment(camera_id='cam0', global_target_id=7, bearing=1.2, elevation=-0.03,
                   feature=[0.6, 0.8], locked=True)
    a.world_position.x, a.world_position.y = 10.0, 100.0
    spec = mc.spec_from_assignment(a, 12, head)
    assert (spec.target_id, spec.decision_step, spec.locked) == (7, 12, True)
    assert spec.distance == pytest.approx(100.0) and spec.bearing == 1.2
    assert np.allclose(spec.feature, [0.6, 0.8])
    unknown = mc.spec_from_assignment(Assignment(camera_id='cam0', global_target_id=3), 1, head)
    assert not unknown.has_bearing and unknown.feature is None and math.isnan(unknown.distance)
    assert mc.spec_from_assignment(Assignment(global_target_id=Assignment.NO_TARGET), 1, head) is None
    back = mc.assignment_from_spec(TaskSpec(target_id=7, bearing=1.2, elevation=-0.03), 'cam0')
    assert (back.global_target_id, back.bearing, back.elevation) == (7, 1.2, -0.03)
    a.bearing = float('inf')
    with pytest.raises(mc.MessageError, match='bearing'):
        mc.spec_from_assignment(a, 1, head)


def test_command_and_image_conversions():
    r = HeadRequest(mode=0, pan_rate=0.1, tilt_rate=-0.05, zoom_rate=1.0, duration=0.5)
    assert mc.request_from_msg(mc.request_to_msg(r)) == r
    bgr = np.random.default_rng(1).integers(0, 255, (6, 5, 3), dtype=np.uint8)
    for enc in ('bgr8', 'rgb8'):
        assert np.array_equal(mc.image_from_msg(mc.image_to_msg(bgr, enc)), bgr)
    padded = Image(height=2, width=2, encoding='mono8', step=4, data=bytes([1, 2, 0, 0, 3, 4, 0, 0]))
    assert mc.image_from_msg(padded)[:, :, 0].tolist() == [[1, 2], [3, 4]]
    with pytest.raises(mc.MessageError, match='encoding'):
        mc.image_from_msg(Image(height=1, width=1, encoding='yuv422', step=2, data=b'ab'))
    with pytest.raises(mc.MessageError, match='bytes'):
        mc.image_from_msg(Image(height=2, width=2, encoding='rgb8', step=6, data=b'abc'))
