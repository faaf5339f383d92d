"""Standalone mode picks the lowest-confidence unhandled target and never the same one twice."""
import math

import numpy as np
import pytest

from ptz_common.detection import Detection
from ptz_common.head import HeadState
from ptz_lea_node.standalone import StandaloneConfig, StandalonePicker


def det(conf, bearing, feature=None):
    return Detection('person', conf, cx=10, cy=10, width=5, height=10, image_width=640,
                     image_height=360, bearing=bearing, elevation=-0.02, feature=feature)


def test_picks_lowest_confidence_below_done():
    p = StandalonePicker(StandaloneConfig(success_threshold=0.9))
    dets = [det(0.6, 0.1), det(0.4, 0.5), det(0.95, 0.9)]
    assert p.pick(dets).bearing == 0.5
    assert p.pick([det(0.95, 0.9)]) is None
    spec = p.spec_for(dets[1], decision_step=3)
    assert spec.target_id == -1 and spec.bearing == 0.5 and spec.class_name == 'person'
    assert math.isnan(spec.distance)          # no ground point, no head: no estimate


def test_the_distance_is_the_lea_s_own_ground_point_estimate():
    # No planner, no fused distance: the mount-to-foot distance of the detection's ground point.
    head = HeadState(pan=0.0, tilt=0.0, zoom=1.0, mount_x=10.0, mount_y=0.0, mount_z=6.0)
    d = det(0.4, 0.5).with_(ground=(10.0, 80.0, 0.0))
    spec = StandalonePicker().spec_for(d, head=head)
    assert spec.distance == pytest.approx(math.hypot(80.0, 6.0))
    assert math.isnan(StandalonePicker().spec_for(det(0.4, 0.5), head=head).distance)


def test_handled_targets_are_skipped_by_direction_and_appearance():
    p = StandalonePicker(StandaloneConfig(same_angle=0.02))
    a, b = np.array([1.0, 0.0], np.float32), np.array([0.0, 1.0], np.float32)
    p.remember(0.5, -0.02, a)
    assert p.pick([det(0.4, 0.505, a), det(0.6, 0.1)]).bearing == 0.1
    # Same direction but a different appearance: another target that walked there.
    assert p.pick([det(0.4, 0.505, b)]).bearing == 0.505
    p.remember(0.1, -0.02)
    assert p.pick([det(0.4, 0.505, a), det(0.6, 0.1)]) is None
