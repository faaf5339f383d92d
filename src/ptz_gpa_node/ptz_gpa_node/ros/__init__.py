"""gpa_node's message converters (LeaStatus -> LeaReport, GlobalTarget(Array), the planner's
view of a DetectionArray). What the GPA shares with the other nodes (PtzState, Detection(Array),
Assignment(Array)) is in ``ptz_common.ros``."""
