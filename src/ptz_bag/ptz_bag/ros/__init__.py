"""The rclpy side of ptz_bag: QoS conversion and message classes (imported by the nodes only)."""
