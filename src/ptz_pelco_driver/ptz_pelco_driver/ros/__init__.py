"""ROS boundary helpers shared by the driver nodes: message conversions and parameter plumbing."""
