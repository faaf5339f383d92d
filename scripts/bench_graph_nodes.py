#!/usr/bin/env python3
"""The bare pass-through graph of scripts/bench_graph.py: the real graph's loop hops with the
same message types, sizes and QoS, the same process layout (one simulator process, one process
per camera, one planner process), and no processing at all.

    python scripts/bench_graph_nodes.py sim --cameras cam0,cam1,cam2 [--rate 10] [--width 640 --height 360]
    python scripts/bench_graph_nodes.py lea --camera cam0 [--detections 2]
    python scripts/bench_graph_nodes.py gpa --cameras cam0,cam1,cam2 [--period 0.5]

- sim: every 1/rate s, one prebuilt rgb8 Image per camera on /<cam>/image_raw (stamped now,
  reliable depth 2 as sim_node), then a SimTruth with only the tick's stamp and step on
  /sim/truth (the benchmark counts published frames there, as for sim_node); subscribes
  /<cam>/ptz/cmd as sim_node does.
- lea: on each image, a DetectionArray with ``--detections`` detections (128-d features, the
  image's header) on /<cam>/detections. On an AssignmentArray row for its camera it does what
  lea_node does with a new task: nothing until its next image, then, after that image's
  detections, a PtzCommand on /<cam>/ptz/cmd and a LeaStatus (DONE, naming the decision step) on
  /<cam>/lea/status (lea_node applies a task on the next frame: it needs that frame's
  detections to find its target).
- gpa: subscribes every camera's detections and lea/status; on a ``--check-rate`` Hz timer (as
  gpa_node checks whether a decision is due), once ``--period`` s passed since its last
  decision, an AssignmentArray (a row per camera, feature and probabilities filled, stamped
  now) on /gpa/assignments, latched as gpa_node's.

QoS profiles are the real nodes' (``QOS`` below names where each comes from). The nodes spin
with ``ptz_common.ros.spin`` as the real ones do, so SIGINT / SIGTERM stop them cleanly.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from ptz_interfaces.msg import (Assignment, AssignmentArray, Detection, DetectionArray, LeaStatus,
                                PtzCommand, SimTruth)
from sensor_msgs.msg import Image

FEATURE_DIM = 128      # lea_node's feature_dim default, what gpa_node receives

# The real nodes' profiles: sim_node.image_qos, lea_node's image subscription, the reliable
# depth-10 topics of lea_node and gpa_node, gpa_node's latched assignments.
QOS = {
    'image_pub': QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE,
                            history=HistoryPolicy.KEEP_LAST),
    'reliable': QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
    'latched': QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL),
    'evaluation': QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST),       # sim_node's /sim/truth
}


def image_sub_qos() -> QoSProfile:
    """lea_node's default image subscription profile (the real node's own, so both graphs
    match)."""
    try:
        from ptz_lea_node.config import LeaNodeConfig
        from ptz_lea_node.lea_node import image_qos
    except ImportError:       # a workspace from before lea_node had image_qos
        return qos_profile_sensor_data
    return image_qos(LeaNodeConfig().image_qos)


def _now(node: Node):
    return node.get_clock().now().to_msg()


class BareSim(Node):
    def __init__(self, cameras: list[str], rate: float, width: int, height: int):
        super().__init__('bare_sim')
        rng = np.random.default_rng(0)
        # Prebuilt once: a simulator that renders nothing. Random pixels, so no transport can
        # compress them.
        self.images = []
        self.pubs = []
        for cam in cameras:
            img = Image(height=height, width=width, encoding='rgb8', is_bigendian=0, step=3 * width)
            img.header.frame_id = f'{cam}_optical_frame'
            img.data = rng.integers(0, 256, (height, width, 3), dtype=np.uint8).tobytes()
            self.images.append(img)
            self.pubs.append(self.create_publisher(Image, f'/{cam}/image_raw', QOS['image_pub']))
            self.create_subscription(PtzCommand, f'/{cam}/ptz/cmd', lambda msg: None, QOS['reliable'])
        self.truth_pub = self.create_publisher(SimTruth, '/sim/truth', QOS['evaluation'])
        self.step = 0
        self.create_timer(1.0 / rate, self.on_timer)

    def on_timer(self) -> None:
        stamp = _now(self)
        for img, pub in zip(self.images, self.pubs):
            img.header.stamp = stamp
            pub.publish(img)
        self.step += 1
        tick = SimTruth(step=self.step)
        tick.header.stamp = stamp
        self.truth_pub.publish(tick)


class BareLea(Node):
    def __init__(self, camera: str, detections: int):
        super().__init__('bare_lea', namespace=f'/{camera}')
        self.camera = camera
        rng = np.random.default_rng(abs(hash(camera)) % 2 ** 32)
        self.template = []
        for k in range(detections):
            f = rng.standard_normal(FEATURE_DIM).astype(np.float32)
            self.template.append(Detection(class_name='person', confidence=0.5, cx=100.0 + 50 * k,
                                           cy=180.0, width=20.0, height=40.0,
                                           feature=(f / np.linalg.norm(f)).tolist()))
        self.pending: tuple[int, int] | None = None   # (decision step, target) not yet acted on
        self.create_subscription(Image, 'image_raw', self.on_image, image_sub_qos())
        self.create_subscription(AssignmentArray, '/gpa/assignments', self.on_assignments,
                                 QOS['reliable'])
        self.pub_dets = self.create_publisher(DetectionArray, 'detections', QOS['reliable'])
        self.pub_cmd = self.create_publisher(PtzCommand, 'ptz/cmd', QOS['reliable'])
        self.pub_status = self.create_publisher(LeaStatus, 'lea/status', QOS['reliable'])

    def on_image(self, img: Image) -> None:
        self.pub_dets.publish(DetectionArray(header=img.header, camera_id=self.camera,
                                             image_width=img.width, image_height=img.height,
                                             detections=self.template))
        if self.pending is not None:
            cmd = PtzCommand(mode=PtzCommand.MODE_VELOCITY, pan_rate=0.1, duration=0.5)
            cmd.header.stamp = _now(self)
            self.pub_cmd.publish(cmd)
            # DONE at once: every later row is a new task again (the benchmark's loss count
            # expects a take for each).
            step, target = self.pending
            status = LeaStatus(camera_id=self.camera, state=LeaStatus.STATE_DONE,
                               global_target_id=target, decision_step=step)
            status.header.stamp = _now(self)
            self.pub_status.publish(status)
            self.pending = None

    def on_assignments(self, msg: AssignmentArray) -> None:
        for a in msg.assignments:
            if a.camera_id == self.camera and a.global_target_id != Assignment.NO_TARGET \
                    and not a.locked:
                self.pending = (int(msg.decision_step), int(a.global_target_id))


class BareGpa(Node):
    def __init__(self, cameras: list[str], period: float, check_rate: float):
        super().__init__('bare_gpa')
        self.period = period
        self.last = -float('inf')
        self.step = 0
        rng = np.random.default_rng(1)
        self.rows = []
        for k, cam in enumerate(cameras):
            f = rng.standard_normal(FEATURE_DIM).astype(np.float32)
            self.rows.append(Assignment(camera_id=cam, global_target_id=k, class_name='person',
                                        feature=(f / np.linalg.norm(f)).tolist(),
                                        has_bearing=True, bearing=1.5, elevation=-0.05,
                                        probabilities=[1.0 / len(cameras)] * len(cameras)))
        for cam in cameras:
            self.create_subscription(DetectionArray, f'/{cam}/detections', lambda msg: None,
                                     QOS['reliable'])
            self.create_subscription(LeaStatus, f'/{cam}/lea/status', lambda msg: None,
                                     QOS['reliable'])
        self.pub = self.create_publisher(AssignmentArray, '/gpa/assignments', QOS['latched'])
        self.create_timer(1.0 / check_rate, self.on_tick)

    def on_tick(self) -> None:
        now = time.monotonic()
        if now - self.last < self.period:
            return
        self.last = now
        self.step += 1
        out = AssignmentArray(decision_step=self.step, target_ids=list(range(len(self.rows))),
                              assignments=self.rows)
        out.header.stamp = _now(self)
        out.header.frame_id = 'world'
        self.pub.publish(out)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('role', choices=('sim', 'lea', 'gpa'))
    p.add_argument('--cameras', default='', help='comma-separated camera ids (sim, gpa)')
    p.add_argument('--camera', default='', help='this LEA\'s camera id (lea)')
    p.add_argument('--rate', type=float, default=10.0, help='images per second per camera (sim)')
    p.add_argument('--width', type=int, default=640)
    p.add_argument('--height', type=int, default=360)
    p.add_argument('--detections', type=int, default=2, help='detections per frame (lea)')
    p.add_argument('--period', type=float, default=0.5,
                   help='s between decisions (gpa; gpa_node\'s min_decision_interval)')
    p.add_argument('--check-rate', type=float, default=10.0,
                   help='Hz of the decision check (gpa; gpa_node\'s check_rate)')
    a = p.parse_args(argv)
    cams = [c for c in a.cameras.split(',') if c]
    if a.role in ('sim', 'gpa') and not cams:
        p.error(f'{a.role} needs --cameras')
    if a.role == 'lea' and not a.camera:
        p.error('lea needs --camera')
    init_for_clean_shutdown(args=[])
    node = None
    try:
        if a.role == 'sim':
            node = BareSim(cams, a.rate, a.width, a.height)
        elif a.role == 'lea':
            node = BareLea(a.camera, a.detections)
        else:
            node = BareGpa(cams, a.period, a.check_rate)
        spin_node(node)
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
