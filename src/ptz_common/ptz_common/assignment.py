"""The Global Planner's task for one camera, ROS-free: mirrors of ptz_interfaces/msg/Assignment
and AssignmentArray. Where the planner does not know where to look, ``bearing`` and
``elevation`` are NaN; where it does not know the target's position, ``world_position`` is None
and ``distance`` NaN (the message's ``has_bearing`` / ``position_known`` flags, translated by
``ptz_common.ros.assignment``)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

NO_TARGET = -1


@dataclass(frozen=True)
class Assignment:
    camera_id: str
    target_id: int = NO_TARGET                 # global target id; NO_TARGET = stay idle
    feature: np.ndarray | None = None          # appearance feature of the target
    bearing: float = math.nan                  # rad, world yaw from this camera's mount
    elevation: float = math.nan                # rad
    world_position: tuple[float, float, float] | None = None   # m, fused position
    probabilities: tuple[float, ...] = ()      # this camera's row, columns = target_ids
    locked: bool = False                       # repeats a running task
    class_name: str = ''                       # the target's class; '' = unknown
    distance: float = math.nan                 # m, ground distance from this camera's mount to
                                               # world_position; NaN if unknown
    velocity: tuple[float, float] = (0.0, 0.0)  # m/s, fused ground velocity at the decision's
                                               # stamp (with world_position); (0, 0) if unknown

    @property
    def idle(self) -> bool:
        return self.target_id == NO_TARGET

    @property
    def has_bearing(self) -> bool:
        return math.isfinite(self.bearing) and math.isfinite(self.elevation)

    @property
    def position_known(self) -> bool:
        return self.world_position is not None

    def distance_from(self, origin) -> float:
        """Ground distance from ``origin`` (x, y[, z]) to the fused position; NaN if unknown."""
        if self.world_position is None:
            return math.nan
        return math.hypot(self.world_position[0] - origin[0], self.world_position[1] - origin[1])


@dataclass(frozen=True)
class AssignmentSet:
    """One planner decision: a task per camera (AssignmentArray)."""
    decision_step: int
    target_ids: tuple[int, ...] = ()
    assignments: tuple[Assignment, ...] = field(default_factory=tuple)
    stamp: float = 0.0

    def for_camera(self, camera_id: str) -> list[Assignment]:
        return [a for a in self.assignments if a.camera_id == camera_id]
