"""The LEA's own message conversions (LeaStatus, Image <-> numpy). Everything the workspace
shares (PtzState, PtzCommand, Detection(Array), Assignment(Array)) is in ``ptz_common.ros``.
With the Node file, the only part of ptz_lea_node that imports message types."""
