"""The simulator's own message conversions (SimTruth, SimMetrics, CameraInfo, Image,
DiagnosticStatus). PtzCommand, PtzState, JointState and Detection are converted by
``ptz_common.ros``; with the ``*_node.py`` files, this is the only place in the package that
imports message types."""
