"""viz_node, given one camera's head state, image, detection, LEA status, the planner's
assignment and fused target, publishes the MarkerArray (wedge from the mount, the assignment
line and the fused target where they are) and the mosaic Image (the live image under the
LEA target's box, drawn where the detection is)."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytestmark = pytest.mark.slow

MOUNT = (-150.0, 0.0, 6.0)
TARGET = (-140.0, 80.0)
IMAGE = (320, 180)
FILL = (90, 120, 60)
DET = dict(cx=200.0, cy=90.0, width=20.0, height=30.0)


def inputs(stamp):
    from geometry_msgs.msg import Point
    from ptz_interfaces.msg import (Assignment, AssignmentArray, Detection, DetectionArray, GlobalTarget,
                                    GlobalTargetArray, LeaStatus, PtzState)
    from sensor_msgs.msg import Image
    state = PtzState(camera_id='cam0', pan=0.2, tilt=-0.05, zoom=2.0, hfov=0.55, vfov=0.32,
                     mount_position=Point(x=MOUNT[0], y=MOUNT[1], z=MOUNT[2]), mount_yaw=math.pi / 2)
    det = Detection(track_id=-1, truth_id=-1, class_name='person', confidence=0.8, has_ground_position=True,
                    ground_position=Point(x=TARGET[0] + 1.0, y=TARGET[1] - 1.0, z=0.0), **DET)
    dets = DetectionArray(camera_id='cam0', image_width=IMAGE[0], image_height=IMAGE[1], detections=[det])
    status = LeaStatus(camera_id='cam0', state=LeaStatus.STATE_ENHANCING, global_target_id=3, confidence=0.8)
    assign = AssignmentArray(decision_step=1, target_ids=[3], assignments=[Assignment(
        camera_id='cam0', global_target_id=3, position_known=True, world_position=Point(x=TARGET[0], y=TARGET[1]))])
    fused = GlobalTargetArray(targets=[GlobalTarget(id=3, class_name='person', position_known=True,
                                                    position=Point(x=TARGET[0], y=TARGET[1]))])
    img = Image(height=IMAGE[1], width=IMAGE[0], encoding='rgb8', step=IMAGE[0] * 3,
                data=np.tile(np.array(FILL, np.uint8), IMAGE[0] * IMAGE[1]).tobytes())
    for m in (state, dets, status, assign, fused, img):
        m.header.stamp = stamp
    return {'/cam0/ptz/state': state, '/cam0/detections': dets, '/cam0/lea/status': status,
            '/gpa/assignments': assign, '/gpa/targets': fused, '/cam0/image_raw': img}


def test_viz_node_publishes_markers_and_mosaic(ros, launch):
    from ptz_interfaces.msg import AssignmentArray, DetectionArray, GlobalTargetArray, LeaStatus, PtzState
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    from visualization_msgs.msg import Marker, MarkerArray

    from ptz_viz.mosaic import CAPTION, LEA_BOX, tile_box, tile_origin
    from ptz_viz.node_config import VizNodeConfig
    from ptz_viz.topic_frames import camera_frame, boxes
    node = launch('ptz_viz', 'viz_node', params={'camera_ids': ['cam0'], 'rate_hz': 5.0})
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    types = {'/cam0/ptz/state': PtzState, '/cam0/detections': DetectionArray, '/cam0/lea/status': LeaStatus,
             '/gpa/assignments': AssignmentArray, '/gpa/targets': GlobalTargetArray, '/cam0/image_raw': Image}
    pubs = {t: ros.node.create_publisher(k, t, latched if t == '/gpa/assignments' else reliable) for t, k in types.items()}
    markers, mosaics = ros.collect(MarkerArray, '/viz/markers', reliable), ros.collect(Image, '/viz/mosaic', reliable)
    style = VizNodeConfig().style
    msgs = inputs(ros.node.get_clock().now().to_msg())
    cam = camera_frame(msgs['/cam0/ptz/state'], msgs['/cam0/detections'])
    x0, y0, x1, y1 = tile_box(boxes(msgs['/cam0/detections'])[1][0], cam, style.tile)
    ox, oy = tile_origin(0, style)

    def lea_box_drawn():
        if not mosaics:
            return False
        m = mosaics[-1]
        img = np.frombuffer(bytes(m.data), np.uint8).reshape(m.height, m.width, 3)
        # The image (best effort) may come after the boxes: wait for both.
        return (tuple(img[oy + (y0 + y1) // 2, ox + x0]) == LEA_BOX == tuple(img[oy + y1, ox + (x0 + x1) // 2])
                and tuple(img[oy + 200, ox + 20]) == FILL)

    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not lea_box_drawn():
        for t, p in pubs.items():
            p.publish(msgs[t])
        ros.spin_for(0.3)
    assert lea_box_drawn(), f'no mosaic with the LEA box on the live image (got {len(mosaics)})\n{node.log()[-2000:]}'
    m = mosaics[-1]
    assert (m.encoding, m.width, m.height) == ('rgb8', style.tile[0], CAPTION + style.header + style.tile[1] + style.inset_height)

    arr = markers[-1]
    assert arr.markers[0].action == Marker.DELETEALL
    by_ns = {}
    for mk in arr.markers[1:]:
        by_ns.setdefault(mk.ns, []).append(mk)
    fov = [mk for mk in by_ns['fov'] if mk.type == Marker.TRIANGLE_LIST][0]
    assert (fov.points[0].x, fov.points[0].y) == MOUNT[:2] and fov.header.frame_id == 'world'
    # Its far edge lies along mount_yaw + pan, +- hfov / 2.
    bearings = sorted(math.atan2(p.y - MOUNT[1], p.x - MOUNT[0]) for p in fov.points if (p.x, p.y) != MOUNT[:2])
    assert bearings[0] == pytest.approx(math.pi / 2 + 0.2 - 0.275) and bearings[-1] == pytest.approx(math.pi / 2 + 0.2 + 0.275)
    line = by_ns['assignments'][0]
    assert [(p.x, p.y) for p in line.points] == [MOUNT[:2], TARGET]
    fused = by_ns['fused'][0]
    assert (fused.pose.position.x, fused.pose.position.y) == TARGET
    assert node.alive()
