"""Relay: republish every message of one ptz_interfaces type from /relay/in to
/relay/out (latched, depth 10).

Usage: relay.py <MessageName>. Used by the round-trip tests as the second process."""
import importlib
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile


def main() -> None:
    name = sys.argv[1]
    msg_type = getattr(importlib.import_module('ptz_interfaces.msg'), name)
    rclpy.init()
    node = rclpy.create_node(f'relay_{name.lower()}')
    # Latched, so a reader whose match lands after the republish still gets every message:
    # the graph showing our publisher does not mean the test's reader is matched yet.
    latched = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(msg_type, '/relay/out', latched)
    node.create_subscription(msg_type, '/relay/in', pub.publish, 10)
    node.get_logger().info('relay ready')
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
