"""lea_node's parameter file documents exactly its config fields with the same defaults; the
config refuses bad values by name; the LEA's own conversions (LeaStatus, Image) are symmetric
and reject bad messages with clear errors; the rule Assignment -> TaskSpec."""
import math

import numpy as np
import pytest
import yaml

from harness import INSTALL, ROOT
from ptz_common.assignment import NO_TARGET, Assignment
from ptz_common.head import HeadState
from ptz_common.ros import MessageError
from sensor_msgs.msg import Image

from ptz_lea_node.config import LeaNodeConfig
from ptz_lea_node.executor import Status
from ptz_lea_node.ros.messages import image_from_msg, image_to_msg, status_to_msg
from ptz_lea_node.task import TaskState, spec_from_assignment

CONFIG = ROOT / 'src' / 'ptz_lea_node' / 'config' / 'lea_node.yaml'


def test_yaml_documents_every_parameter_with_its_default():
    params = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    defaults = LeaNodeConfig.defaults()
    assert set(params) == set(defaults)
    for name, value in defaults.items():
        assert params[name] == value, name
    text = CONFIG.read_text()
    for name in defaults:  # every parameter line carries a comment
        line = next(l for l in text.splitlines() if l.strip().startswith(name + ':'))
        assert '#' in line, name
    assert (INSTALL / 'ptz_lea_node' / 'share' / 'ptz_lea_node' / 'config' / 'lea_node.yaml').exists()


def test_config_from_values_coerces_and_names_bad_parameters():
    cfg = LeaNodeConfig.from_values({'settle_time': 1, 'durations': [1, 2], 'max_steps': 7})
    assert cfg.settle_time == 1.0 and isinstance(cfg.settle_time, float)
    assert cfg.durations == [1.0, 2.0] and cfg.max_steps == 7
    assert cfg.runtime_config().settle_time == 1.0 and cfg.executor_config().task.max_steps == 7
    with pytest.raises(ValueError, match='parameter max_steps: expected int'):
        LeaNodeConfig.from_values({'max_steps': 'many'})
    with pytest.raises(ValueError, match="policy 'magic' is not one of") as exc:
        LeaNodeConfig.from_values({'policy': 'magic', 'slew_timeout': 0.0})
    assert 'slew_timeout must be > 0' in str(exc.value)
    with pytest.raises(ValueError, match='unknown'):
        LeaNodeConfig.from_values({'settle': 0.1})


def test_assignment_to_spec():
    head = HeadState(mount_x=10.0, mount_y=0.0)
    a = Assignment(camera_id='cam0', target_id=7, bearing=1.2, elevation=-0.03,
                   feature=np.array([0.6, 0.8], np.float32), world_position=(10.0, 100.0, 0.0),
                   locked=True)
    spec = spec_from_assignment(a, 12, head)
    assert (spec.target_id, spec.decision_step, spec.locked) == (7, 12, True)
    assert spec.distance == pytest.approx(100.0) and spec.bearing == 1.2
    assert np.allclose(spec.feature, [0.6, 0.8])
    # Position unknown to the planner: no bearing and no distance, search where it is.
    unknown = spec_from_assignment(Assignment(camera_id='cam0', target_id=3), 1, head)
    assert not unknown.has_bearing and unknown.feature is None and math.isnan(unknown.distance)
    # The planner's class goes to the comparator; the planner's distance is taken as it is.
    assert spec.class_name == ''
    given = spec_from_assignment(Assignment(camera_id='cam0', target_id=7, class_name='vehicle',
                                            world_position=(10.0, 100.0, 0.0), distance=99.0),
                                 1, head)
    assert given.class_name == 'vehicle' and given.distance == 99.0
    # No head state yet: a position without a distance has none; the planner's distance stays.
    assert math.isnan(spec_from_assignment(a, 12, None).distance)
    assert spec_from_assignment(Assignment(camera_id='cam0', target_id=7, distance=99.0,
                                           world_position=(10.0, 100.0, 0.0)), 1, None).distance == 99.0
    assert spec_from_assignment(Assignment(camera_id='cam0', target_id=NO_TARGET), 1, head) is None


def test_status_and_image_conversions():
    s = Status(state=TaskState.ENHANCING, target_id=4, track_id=2, decision_step=9, confidence=0.5,
               start_confidence=0.3, best_confidence=0.6, steps=3, max_steps=40,
               last_action_type=5, last_action_duration=0.5, message='enhancing', truth_id=11)
    m = status_to_msg(s, 'cam0')
    assert (m.camera_id, m.state, m.global_target_id, m.decision_step, m.steps) == ('cam0', 3, 4, 9, 3)
    assert m.confidence == pytest.approx(0.5) and m.last_action_duration == pytest.approx(0.5)
    bgr = np.random.default_rng(1).integers(0, 255, (6, 5, 3), dtype=np.uint8)
    for enc in ('bgr8', 'rgb8'):
        assert np.array_equal(image_from_msg(image_to_msg(bgr, enc)), bgr)
    padded = Image(height=2, width=2, encoding='mono8', step=4, data=bytes([1, 2, 0, 0, 3, 4, 0, 0]))
    assert image_from_msg(padded)[:, :, 0].tolist() == [[1, 2], [3, 4]]
    with pytest.raises(MessageError, match='encoding'):
        image_from_msg(Image(height=1, width=1, encoding='yuv422', step=2, data=b'ab'))
    with pytest.raises(MessageError, match='bytes'):
        image_from_msg(Image(height=2, width=2, encoding='rgb8', step=6, data=b'abc'))
