"""What one moment of an episode shows, ROS-free: the data every picture is drawn from.

An ``EpisodeFrame`` holds, per camera, the head pose and the boxes of that moment, the LEA's
task and the planner's assignment; per target its ground-truth pose and enhanced flag (when a
simulator provides truth); and the planner's fused targets. ``episode_frames`` fills it from
the fast simulator or from a bag, ``ros.convert`` from live topics; the mosaic, the top-down
map, the ROS markers and the Foxglove scene only read it. No pixels are stored: a bag holds no
images, so camera views are drawn by ``scene.Scene`` from the frame (or taken from a live
image topic).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

NO_ID = -1


@dataclass(frozen=True)
class Box:
    """One detection, in pixels of its ``CameraFrame.image_size`` (origin top-left)."""
    cx: float
    cy: float
    width: float
    height: float
    confidence: float
    class_name: str = ''
    track_id: int = NO_ID        # the detector's or LEA's track; NO_ID where it gives none
    truth_id: int = NO_ID        # simulator truth (pictures and tests only)
    ground: tuple[float, float] | None = None   # m, foot point of the box on z = 0
    global_id: int = NO_ID       # fused target this box was matched to (``match_global_ids``)

    @property
    def corners(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) px."""
        return (self.cx - self.width / 2, self.cy - self.height / 2,
                self.cx + self.width / 2, self.cy + self.height / 2)


@dataclass(frozen=True)
class CameraFrame:
    camera_id: str
    pan: float                   # rad, PtzState conventions (REP 103)
    tilt: float
    zoom: float                  # magnification
    hfov: float                  # rad
    mount: tuple[float, float, float]   # m, optical centre in the world frame
    mount_yaw: float             # rad, world yaw of pan = 0
    rates: tuple[float, float, float] = (0.0, 0.0, 0.0)   # pan, tilt rad/s, zoom as PtzState.zoom_rate
    image_size: tuple[int, int] = (640, 360)   # px the boxes refer to
    boxes: tuple[Box, ...] | None = None       # None: no detections of this moment were received
    box_source: str = ''         # 'lea': what the LEA published; 'sim': the simulator's detector
    assigned_id: int = NO_ID     # global target of this camera's assignment (NO_ID: idle)
    assigned_position: tuple[float, float] | None = None   # m, the planner's fused position of it
    lea_state: str = ''          # LEA task state name ('' when unknown)
    lea_confidence: float = 0.0  # the LEA's current confidence of its target
    lea_truth_id: int = NO_ID    # truth id of the LEA's matched detection (fast simulator only)

    @property
    def bearing(self) -> float:
        """rad, world yaw of the optical axis."""
        return self.mount_yaw + self.pan

    def lea_box(self) -> Box | None:
        """The box of the LEA's target: the detection the LEA matched where that is known
        (the fast simulator), else the box matched to the assigned global target."""
        if not self.boxes or self.assigned_id == NO_ID:
            return None
        if self.lea_truth_id != NO_ID:
            exact = [b for b in self.boxes if b.truth_id == self.lea_truth_id]
            if exact:
                return exact[0]
        same = [b for b in self.boxes if b.global_id == self.assigned_id]
        return same[0] if same else None


@dataclass(frozen=True)
class TargetFrame:
    """A target's ground truth at this moment."""
    id: int
    class_name: str
    x: float
    y: float
    heading: float
    enhanced: bool


@dataclass(frozen=True)
class FusedTarget:
    """One of the planner's global targets (GlobalTarget / GlobalTargetArray)."""
    id: int
    x: float
    y: float
    position_known: bool
    enhanced: bool


@dataclass(frozen=True)
class EpisodeFrame:
    time: float                              # s of simulated time (or the stamp, live)
    cameras: tuple[CameraFrame, ...]
    targets: tuple[TargetFrame, ...] = ()    # truth; () without a simulator
    fused: tuple[FusedTarget, ...] = ()
    decision_step: int = 0                   # the planner's latest decision (0: none yet)

    def camera(self, camera_id: str) -> CameraFrame:
        for c in self.cameras:
            if c.camera_id == camera_id:
                return c
        raise KeyError(f'frame has no camera {camera_id!r} (have {[c.camera_id for c in self.cameras]})')


def match_global_ids(cam: CameraFrame, fused: tuple[FusedTarget, ...], gate_m: float = 5.0,
                     gate_fraction: float = 0.1) -> CameraFrame:
    """The camera frame with each box's ``global_id`` set to the nearest fused target with a
    known position, when its foot point lies within ``gate_m`` m plus ``gate_fraction`` of the
    box's distance from the camera (foot points of far boxes are less certain). Why guess at
    all: gpa_node publishes its fused targets but not which detection it matched to which, and
    the simulator's detector gives no track ids; this puts the planner's ids on the boxes the
    way a person would, by position. Boxes without a foot point stay unmatched."""
    known = [t for t in fused if t.position_known]
    if not cam.boxes or not known:
        return cam
    out = []
    for b in cam.boxes:
        gid = NO_ID
        if b.ground is not None:
            dist = math.hypot(b.ground[0] - cam.mount[0], b.ground[1] - cam.mount[1])
            best = min(known, key=lambda t: math.hypot(t.x - b.ground[0], t.y - b.ground[1]))
            if math.hypot(best.x - b.ground[0], best.y - b.ground[1]) <= gate_m + gate_fraction * dist:
                gid = best.id
        out.append(replace(b, global_id=gid))
    return replace(cam, boxes=tuple(out))


def with_global_ids(frame: EpisodeFrame, **gates) -> EpisodeFrame:
    """``match_global_ids`` on every camera of the frame."""
    return replace(frame, cameras=tuple(match_global_ids(c, frame.fused, **gates) for c in frame.cameras))


@dataclass
class Episode:
    """The frames of one episode and the scenario they belong to (None where unknown: live)."""
    frames: list[EpisodeFrame]
    scenario: object = None                  # ptz_sim_node.scenario.Scenario
    source: str = ''                         # 'fast sim <spec>' or 'bag <path>'
    notes: list[str] = field(default_factory=list)   # what was missing or guessed, for captions

    def since_first_decision(self) -> list[EpisodeFrame]:
        """The frames from the planner's first decision on, as the evaluation's episode starts
        (a recorded graph spends its first seconds starting up); all where none was made."""
        for k, f in enumerate(self.frames):
            if f.decision_step > 0:
                return self.frames[max(k - 1, 0):]   # and the frame the decision was made on
        return list(self.frames)

    def select(self, count: int, since_first_decision: bool = True) -> list[EpisodeFrame]:
        """At most ``count`` frames evenly spread over the episode's time (from its first
        decision on, see ``since_first_decision``), first and last included: an animation's
        frames (the demo keeps its run time small with few)."""
        if count < 1:
            raise ValueError(f'select: count must be >= 1 (got {count})')
        frames = self.since_first_decision() if since_first_decision else self.frames
        if len(frames) <= count:
            return list(frames)
        if count == 1:
            return [frames[-1]]
        t0, t1 = frames[0].time, frames[-1].time
        picked, k = [], 0
        for j in range(count):
            t = t0 + (t1 - t0) * j / (count - 1)
            while k + 1 < len(frames) and frames[k + 1].time <= t + 1e-9:
                k += 1
            if not picked or picked[-1] is not frames[k]:
                picked.append(frames[k])
        return picked
