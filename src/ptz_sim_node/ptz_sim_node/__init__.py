"""Simulator of PTZ cameras on poles, targets, occluders and a detector-confidence model: ROS-free world core, OpenCV renderer, scenario suites and sim_node."""
