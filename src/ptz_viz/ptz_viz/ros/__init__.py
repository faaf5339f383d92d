"""ROS message conversions of ptz_viz (messages only: no rclpy here)."""
