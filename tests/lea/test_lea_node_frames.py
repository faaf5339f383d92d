"""lea_node's frame pairing with the sim backend, driven by calling its callbacks in-process: a
frame is processed by whichever of its two messages (sim detections, image) completes it, in
order; an image that comes after the next frame's detections still finds its frame; a frame
whose image is lost (a later image came first) is skipped; images are converted only for the
frames processed. (What the graph gets from this is measured by scripts/bench_graph.py.)"""
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from ptz_interfaces.msg import DetectionArray
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

import ptz_lea_node.lea_node as lea_node_module
from ptz_lea_node.lea_node import PENDING_FRAMES, LeaNode


def stamp(k: int) -> Time:
    return Time(sec=100, nanosec=k * 100_000_000)


def dets(k: int) -> DetectionArray:
    msg = DetectionArray(camera_id='cam0', image_width=64, image_height=36)
    msg.header.stamp = stamp(k)
    return msg


def image(k: int) -> Image:
    msg = Image(height=36, width=64, encoding='rgb8', step=64 * 3,
                data=np.full(36 * 64 * 3, k, np.uint8).tobytes())
    msg.header.stamp = stamp(k)
    return msg


@pytest.fixture
def node(ros):
    n = LeaNode(namespace='/cam0', context=ros.context,
                parameter_overrides=[Parameter('policy', value='noop'),
                                     Parameter('standalone', value=False)])
    yield n
    n.destroy_node()


def test_frames_are_paired_in_order_late_images_wait_and_lost_ones_are_skipped(node, monkeypatch):
    seen, converted = [], []
    node.on_frame = lambda s, d, img, header, w, h: seen.append(
        (round(s - 100, 3), None if img is None else int(img[0, 0, 0])))
    real = lea_node_module.image_from_msg
    monkeypatch.setattr(lea_node_module, 'image_from_msg',
                        lambda msg: converted.append(msg.header.stamp.nanosec) or real(msg))

    node.on_sim_detections(dets(0))
    assert seen == []                         # waits for its image
    node.on_image(image(0))
    assert seen == [(0.0, 0)]
    node.on_image(image(1))                   # an image before its detections
    node.on_sim_detections(dets(1))
    assert seen[-1] == (0.1, 1)
    # Frame 2's image is repaired late: it arrives after frame 3's detections.
    node.on_sim_detections(dets(2))
    node.on_sim_detections(dets(3))
    node.on_image(image(2))
    node.on_image(image(3))
    assert seen[-2:] == [(0.2, 2), (0.3, 3)]
    # Frame 4's image never comes: frame 5's image says so, and frame 5 goes on.
    node.on_sim_detections(dets(4))
    node.on_sim_detections(dets(5))
    node.on_image(image(5))
    assert seen[-1] == (0.5, 5) and all(s != 0.4 for s, _ in seen)
    node.on_image(image(6))                   # no detections for it: never converted
    assert len(seen) == 5 and len(converted) == 5
    assert PENDING_FRAMES >= 2
