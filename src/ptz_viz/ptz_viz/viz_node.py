"""viz_node: the system live in RViz (or Foxglove over a ROS bridge).

Subscribes to /sim/truth (optional: only a simulator has it), /gpa/assignments, /gpa/targets
and, per camera, /<cam>/ptz/state, /<cam>/detections, /<cam>/lea/status and (views =
image_raw) /<cam>/image_raw. At ``rate_hz`` it publishes

- /viz/markers (visualization_msgs/MarkerArray): FOV wedges, cameras, targets (truth and the
  planner's fused ones), assignment lines (``ros.convert`` lists the namespaces);
- /viz/mosaic (sensor_msgs/Image, rgb8): every camera's view with boxes, ids, confidence,
  the LEA target highlighted with its offset arrow, and its inset (``mosaic``).

The frame is built from the newest message of each topic (``topic_frames.LatestFrame``).
Nothing is published until some camera's PtzState has arrived.
"""
from __future__ import annotations

import rclpy
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from ptz_interfaces.msg import AssignmentArray, DetectionArray, GlobalTargetArray, LeaStatus, PtzState, SimTruth
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Image
from visualization_msgs.msg import MarkerArray

from .map_layers import layers
from .mosaic import inset_region, inset_size, mosaic, scene_mosaic
from .node_config import VizNodeConfig
from .ros.convert import markers_msg, mosaic_msg, rgb_from_msg
from .topic_frames import ASSIGNMENTS, TARGETS, TRUTH, LatestFrame, resolve_scenario


def declare_config(node: Node) -> VizNodeConfig:
    descriptor = ParameterDescriptor(dynamic_typing=True)
    values = {}
    for name, default in VizNodeConfig.defaults().items():
        value = node.declare_parameter(name, default, descriptor).value
        values[name] = [] if value is None and isinstance(default, list) else value
    return VizNodeConfig.from_values(values)


def crop(image, region, image_size, out_size):
    """The inset from a live image: the region scaled into the image's pixels (no finer
    picture exists live)."""
    import cv2
    h, w = image.shape[:2]
    sx, sy = w / image_size[0], h / image_size[1]
    x0, y0, x1, y1 = (int(round(v)) for v in (region[0] * sx, region[1] * sy, region[2] * sx, region[3] * sy))
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(max(x1, x0 + 1), w), min(max(y1, y0 + 1), h)
    return cv2.resize(image[y0:y1, x0:x1], out_size, interpolation=cv2.INTER_LINEAR)


class VizNode(Node):
    def __init__(self):
        super().__init__('viz_node')
        self.cfg = cfg = declare_config(self)
        self.latest = LatestFrame(cfg.camera_ids)
        self.images: dict = {}
        self.scene = None
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        keep = self.latest.add
        self.create_subscription(SimTruth, TRUTH, lambda m: keep(TRUTH, m), reliable)
        self.create_subscription(AssignmentArray, ASSIGNMENTS, lambda m: keep(ASSIGNMENTS, m), latched)
        self.create_subscription(GlobalTargetArray, TARGETS, lambda m: keep(TARGETS, m), reliable)
        for c in cfg.camera_ids:
            for kind, typ, qos in (('ptz/state', PtzState, qos_profile_sensor_data),
                                   ('detections', DetectionArray, reliable),
                                   ('lea/status', LeaStatus, reliable)):
                topic = f'/{c}/{kind}'
                self.create_subscription(typ, topic, lambda m, t=topic: keep(t, m), qos)
            if cfg.views == 'image_raw':
                self.create_subscription(Image, f'/{c}/image_raw',
                                         lambda m, c=c: self.images.__setitem__(c, m), qos_profile_sensor_data)
        self.pub_markers = self.create_publisher(MarkerArray, '/viz/markers', reliable)
        self.pub_mosaic = self.create_publisher(Image, '/viz/mosaic', reliable)
        self.create_timer(1.0 / cfg.rate_hz, self.on_tick)
        self.get_logger().info(f'viz_node for {list(cfg.camera_ids)}: /viz/markers and /viz/mosaic '
                               f'at {cfg.rate_hz} Hz, views from {cfg.views}')

    def _scene(self):
        """views = render: the Scene of the scenario /sim/truth names (or the parameter)."""
        truth = self.latest.latest.get(TRUTH)
        if truth is None:
            return None
        if self.scene is None or self.scene.scenario.name != truth.scenario:
            from .scene import Scene
            self.scene = Scene(resolve_scenario(truth.scenario, self.cfg.scenario or None))
        return self.scene

    def on_tick(self) -> None:
        now = self.get_clock().now()
        frame = self.latest.frame(now.nanoseconds * 1e-9)
        if frame is None:
            return
        stamp = now.to_msg()
        self.pub_markers.publish(markers_msg(layers(frame, self.cfg.wedge_range), stamp, self.cfg.frame_id))
        style = self.cfg.style
        try:
            if self.cfg.views == 'render':
                scene = self._scene()
                if scene is None:
                    return
                img = scene_mosaic(frame, scene, style)
            else:
                views, crops = {}, {}
                for cam in frame.cameras:
                    msg = self.images.get(cam.camera_id)
                    views[cam.camera_id] = rgb_from_msg(msg) if msg is not None else None
                    lea = cam.lea_box()
                    if views[cam.camera_id] is not None and lea is not None and style.inset_height:
                        size = inset_size(style)
                        crops[cam.camera_id] = crop(views[cam.camera_id], inset_region(lea, cam, size[0] / size[1]),
                                                    cam.image_size, size)
                img = mosaic(frame, views, crops, style)
        except ValueError as exc:   # a bad image, an unknown scenario: say so, keep the markers
            self.get_logger().warning(f'mosaic: {exc}', throttle_duration_sec=10.0)
            return
        self.pub_mosaic.publish(mosaic_msg(img, stamp, self.cfg.frame_id))


def main(args=None) -> None:
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=args)
    node = None
    try:
        node = VizNode()
        spin_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'viz_node: error: {exc}', flush=True)
        raise SystemExit(2)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
