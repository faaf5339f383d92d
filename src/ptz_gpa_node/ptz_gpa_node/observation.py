"""What the planner is allowed to know, ROS-free: exactly what gpa_node hears.

Per camera, the latest PtzState (``HeadState``, which carries the mount pose and the head's
limits), the latest DetectionArray (``Detection`` with rays, foot points and appearance
features; ``truth_id`` is never read here) and the latest LeaStatus (``LeaReport``). The
option-level training env builds a ``PlannerInput`` from the World through the same LEA code
that lea_node runs, and gpa_node builds it from messages; the planner cannot tell them apart.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ptz_common.detection import NO_ID, Detection
from ptz_common.head import HeadState

# LeaStatus.STATE_* (ptz_interfaces/msg/LeaStatus.msg), kept as plain ints so the core stays
# free of message packages.
LEA_IDLE, LEA_SLEWING, LEA_SEARCHING, LEA_ENHANCING, LEA_DONE, LEA_LOST, LEA_FAILED = range(7)
LEA_BUSY = frozenset({LEA_SLEWING, LEA_SEARCHING, LEA_ENHANCING})


@dataclass(frozen=True)
class LeaReport:
    """One camera's LeaStatus, reduced to what the planner uses."""
    state: int = LEA_IDLE
    target_id: int = NO_ID          # global target id of the task, NO_ID when idle
    decision_step: int = 0          # the planner decision the task came from
    confidence: float = 0.0         # current confidence of the task's target
    best_confidence: float = 0.0    # best in this task
    steps: int = 0
    stamp: float = 0.0              # s

    @property
    def busy(self) -> bool:
        return self.state in LEA_BUSY


@dataclass(frozen=True)
class CameraObservation:
    """The latest messages of one camera."""
    camera_id: str
    head: HeadState
    detections: tuple[Detection, ...] = ()
    detections_stamp: float = 0.0   # s, stamp of the image the detections come from
    lea: LeaReport = field(default_factory=LeaReport)


@dataclass(frozen=True)
class PlannerInput:
    """Everything one planner decision may use, cameras in a fixed order."""
    stamp: float
    cameras: tuple[CameraObservation, ...]

    @property
    def camera_ids(self) -> tuple[str, ...]:
        return tuple(c.camera_id for c in self.cameras)


@dataclass(frozen=True)
class Sighting:
    """One camera's detection of a global target in the frame of this decision."""
    camera_id: str
    confidence: float
    bearing: float                  # rad, world yaw of the box centre ray
    elevation: float                # rad
    x_offset: float = 0.0           # (cx - W/2) / W
    y_offset: float = 0.0           # (cy - H/2) / H
    area_ratio: float = 0.0         # box area / image area


@dataclass(frozen=True)
class GlobalTarget:
    """A fused target (one track of the planner's tracker); ids stay stable across decisions."""
    id: int
    class_name: str
    position_known: bool            # position/velocity come from ground foot points
    position: tuple[float, float] = (0.0, 0.0)    # m, world ground plane
    velocity: tuple[float, float] = (0.0, 0.0)    # m/s
    feature: object = None          # np.ndarray, fused L2-normalised appearance, or None
    sightings: tuple[Sighting, ...] = ()          # this decision's detections; () = coasting
    initial_confidence: float = 0.0
    best_confidence: float = 0.0    # best any camera reported for it
    enhanced: bool = False          # some LEA reported DONE on it (the success rule held)
    last_seen: float = 0.0          # s

    @property
    def observing_cameras(self) -> tuple[str, ...]:
        return tuple(s.camera_id for s in self.sightings)
