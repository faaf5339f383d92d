"""ROS-free shared core of PTZ-HRL.

One module per concept, each the only copy in the workspace: ``defaults`` (the paper's camera
values), ``angles``, ``command`` (the PtzCommand mirror and its validation), ``head`` (limits,
mount, state), ``kinematics`` (the head integrator), ``optics`` (zoom -> field of view),
``camera_model`` (pinhole rays and projection), ``detection`` and ``assignment`` (mirrors of
the Detection and Assignment messages). Only ``ptz_common.ros`` imports message types.
"""
