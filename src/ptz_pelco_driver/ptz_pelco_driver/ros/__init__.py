"""ROS boundary helpers of the driver nodes only: parameter plumbing (params.py, head_params.py)
and node plumbing (driver_plumbing.py). Message conversions are ptz_common.ros.ptz."""
