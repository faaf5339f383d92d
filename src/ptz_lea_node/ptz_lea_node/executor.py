"""The Local Executor Agent core: one camera's task, perception to head command, ROS-free.

Each decision takes the detections of the latest frame (with appearance features and world rays)
and the head's state, finds the task's target with the feature comparator, advances the task state
machine, and returns the next head command:

- SLEWING / SEARCHING: absolute moves, wide, to the assignment's bearing and then a small pattern
  around it, until the comparator finds the target;
- ENHANCING: the policy's (type, duration) action as a velocity-with-duration command;
- DONE / LOST / FAILED / IDLE: nothing (the head holds still, keeping an enhanced view).

``runtime.LeaRuntime`` calls it when the previous command has finished, in lea_node and in
evaluation alike; commands are ``ptz_common.command.HeadCommand`` (the PtzCommand mirror).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ptz_common.angles import angle_between, wrap
from ptz_common.command import HeadCommand
from ptz_common.detection import NO_ID, Detection
from ptz_common.head import HeadState

from .action import ActionSpace, ActionType, LeaAction
from .comparator import ComparatorConfig, FeatureComparator, Match, TargetQuery
from .head_model import HeadModel
from .policy import Policy
from .state import Observation, StateBuilder, zoom_fraction
from .task import ACTIVE, TaskConfig, TaskMachine, TaskSpec, TaskState


@dataclass(frozen=True)
class ExecutorConfig:
    task: TaskConfig = field(default_factory=TaskConfig)
    comparator: ComparatorConfig = field(default_factory=ComparatorConfig)
    search_zoom: float = 0.0         # magnification while slewing/searching; 0 = from distance
    search_object_height: float = 1.5    # m, assumed target height for the search zoom
    search_frame_fraction: float = 0.05  # the target should span this much of the frame height
    search_min_hfov: float = math.radians(12)  # rad, never search narrower (bearing errors)
    slew_tolerance: float = 0.15     # fraction of the hfov: pointing error that counts as arrived
    # Search pattern around the expected bearing: (pan, tilt) offsets in fractions of the
    # search view's hfov / vfov; the first is the bearing itself.
    search_pattern: tuple[tuple[float, float], ...] = (
        (0.0, 0.0), (-0.6, 0.0), (0.6, 0.0), (0.0, -0.6), (0.0, 0.6), (-1.2, 0.0), (1.2, 0.0),
        (-0.6, -0.6))
    miss_wait: float = 0.2           # s: a STAY while the target is briefly missing

    def validate(self) -> None:
        self.task.validate()
        self.comparator.validate()
        if not self.search_pattern:
            raise ValueError('search_pattern must have at least one point')
        if not 0 < self.slew_tolerance < 1:
            raise ValueError(f'slew_tolerance must be in (0, 1), got {self.slew_tolerance}')


@dataclass(frozen=True)
class Status:
    """A LeaStatus, ROS-free."""
    state: TaskState
    target_id: int = NO_ID
    track_id: int = NO_ID
    decision_step: int = 0
    confidence: float = 0.0
    start_confidence: float = 0.0
    best_confidence: float = 0.0
    steps: int = 0
    max_steps: int = 0
    last_action_type: int = 0
    last_action_duration: float = 0.0
    message: str = ''
    truth_id: int = NO_ID            # of the matched detection: scoring in evaluation only


class LocalExecutor:
    def __init__(self, policy: Policy, space: ActionSpace, cfg: ExecutorConfig = ExecutorConfig()):
        cfg.validate()
        self.policy, self.space, self.cfg = policy, space, cfg
        self.machine = TaskMachine(cfg.task)
        self.comparator = FeatureComparator(cfg.comparator)
        self.builder = StateBuilder()
        self.query: TargetQuery | None = None
        self.match: Match | None = None
        self.last_action = LeaAction(ActionType.STAY, space.durations[0])
        self._search_anchor: tuple[float, float] | None = None
        self._search_index = 0

    # ---- task life ----------------------------------------------------------------------
    @property
    def state(self) -> TaskState:
        return self.machine.state

    @property
    def spec(self) -> TaskSpec | None:
        return None if self.machine.task is None else self.machine.task.spec

    def assign(self, spec: TaskSpec | None, detections: list[Detection], head: HeadState) -> Status:
        """Start a task (or go idle with None) on the current frame."""
        self.builder.reset()
        self.policy.reset()
        self.match = None
        self._search_anchor = None
        self._search_index = 0
        if spec is None:
            self.machine.clear()
            self.query = None
            return self.status('no task')
        self.query = TargetQuery(feature=spec.feature, bearing=spec.bearing,
                                 elevation=spec.elevation, class_name=spec.class_name,
                                 distance=spec.distance, origin=head.mount_position)
        self.match = self.comparator.find(self.query, detections, head.hfov)
        if self.match is not None:
            self._follow(self.match, head)
        self.machine.start(spec, self.match is not None,
                           self.match.detection.confidence if self.match else 0.0)
        return self.status()

    def _follow(self, m: Match, head: HeadState) -> None:
        d = m.detection
        feature = d.feature if d.feature is not None else self.query.feature
        self.query = dataclasses.replace(self.query, bearing=d.bearing, elevation=d.elevation,
                                         track_id=d.track_id, tracking=True, feature=feature)

    # ---- one decision -------------------------------------------------------------------
    def step(self, detections: list[Detection], head: HeadState) -> tuple[HeadCommand | None, Status]:
        """Perceive the frame, update the task, and return the next command (None = hold)."""
        if self.machine.task is None or self.state not in ACTIVE:
            return None, self.status()
        self.match = self.comparator.find(self.query, detections, head.hfov)
        if self.match is not None:
            self._follow(self.match, head)
        seen = self.match is not None
        conf = self.match.detection.confidence if seen else 0.0
        reached = self.state == TaskState.SLEWING and self._pointing_at_target(head)
        state = self.machine.observe(seen, conf, reached)
        if state == TaskState.SEARCHING and self._search_anchor is None:
            self._search_anchor = (self.query.bearing, self.query.elevation) \
                if self.query.has_position else (head.yaw, head.tilt)
            self._search_index = 0
            # It may have moved since it was last seen: widen the position gate again.
            self.query = dataclasses.replace(self.query, tracking=False)
        if state != TaskState.SEARCHING:
            self._search_anchor = None
        cmd = self._command(state, head)
        if cmd is not None:
            # The budget is checked on the next observation, so the last action still counts.
            self.machine.acted()
        return cmd, self.status()

    def _search_view(self, head: HeadState) -> tuple[float, float, float]:
        """(zoom, hfov, vfov) used for slewing and searching: the widest view unless the
        assignment says how far the target is, then just enough zoom for the detector to see it
        (a far target is below the detection threshold at 1x), but no narrower than
        search_min_hfov so that the bearing's error stays inside the picture."""
        c = self.cfg
        optics = HeadModel.from_state(head).optics
        zoom = c.search_zoom
        spec = self.spec
        if not zoom:
            zoom = head.zoom_limits[0]
            if spec is not None and math.isfinite(spec.distance) and spec.distance > 0:
                # Capped below pi: a very close target simply gets the widest view.
                vfov = min((c.search_object_height / spec.distance) / c.search_frame_fraction,
                           0.999 * math.pi)
                # The hfov whose vfov that is (the aspect ratio is zoom-independent).
                zoom = optics.zoom_for_hfov(
                    2 * math.atan(math.tan(vfov / 2) * optics.aspect_ratio))
            zoom = min(zoom, optics.zoom_for_hfov(c.search_min_hfov))
        zoom = min(max(zoom, head.zoom_limits[0]), head.zoom_limits[1])
        return zoom, optics.hfov(zoom), optics.vfov(zoom)

    def _pointing_at_target(self, head: HeadState) -> bool:
        if not self.query.has_position:
            return True
        pan, tilt = head.aim(self.query.bearing, self.query.elevation)
        err = angle_between(head.yaw, head.tilt, wrap(head.mount_yaw + pan), tilt)
        zoom, _, _ = self._search_view(head)
        return (not head.moving and err <= self.cfg.slew_tolerance * head.hfov
                and abs(math.log(head.zoom / zoom)) < 0.05)

    def _command(self, state: TaskState, head: HeadState) -> HeadCommand | None:
        if state == TaskState.SLEWING:
            zoom, _, _ = self._search_view(head)
            pan, tilt = head.aim(self.query.bearing, self.query.elevation)
            self._set_last(LeaAction(ActionType.STAY, self.space.durations[-1]))
            return HeadCommand.absolute(pan, tilt, zoom)
        if state == TaskState.SEARCHING:
            zoom, hfov, vfov = self._search_view(head)
            dp, dt = self.cfg.search_pattern[self._search_index % len(self.cfg.search_pattern)]
            self._search_index += 1
            b, e = self._search_anchor
            pan, tilt = head.aim(b + dp * hfov, e + dt * vfov)
            self._set_last(LeaAction(ActionType.ZOOM_OUT, self.space.durations[-1]))
            return HeadCommand.absolute(pan, tilt, zoom)
        if state == TaskState.ENHANCING:
            if self.match is None:
                action = LeaAction(ActionType.STAY, self.cfg.miss_wait)
            else:
                obs = Observation.from_detection(self.match.detection,
                                                 zoom_fraction(head.zoom, head.zoom_limits))
                action = self.policy.act(self.builder.build(obs), head)
                self.builder.record(action)
            self._set_last(action)
            v = self.space.velocity(action, head.hfov)
            pr, tr, zr = v.rates(head)
            return HeadCommand.velocity(pr, tr, zr, v.duration)
        return None

    def _set_last(self, action: LeaAction) -> None:
        self.last_action = action

    def status(self, message: str | None = None) -> Status:
        t = self.machine.task
        if t is None:
            return Status(state=TaskState.IDLE, max_steps=self.cfg.task.max_steps,
                          message=message or 'idle')
        det = self.match.detection if self.match is not None else None
        return Status(
            state=t.state, target_id=t.spec.target_id,
            track_id=self.query.track_id if self.query else NO_ID,
            decision_step=t.spec.decision_step, confidence=t.confidence,
            start_confidence=t.start_confidence, best_confidence=t.best_confidence,
            steps=t.steps, max_steps=self.cfg.task.max_steps,
            last_action_type=int(self.last_action.type),
            last_action_duration=self.last_action.duration, message=message or t.message,
            truth_id=det.truth_id if det is not None else NO_ID)
