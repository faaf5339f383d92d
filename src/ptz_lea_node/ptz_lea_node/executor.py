"""The Local Executor Agent core: one camera's task, perception to head command, ROS-free.

Each decision takes the detections of the latest frame (with appearance features and world rays)
and the head's state, finds the task's target with the feature comparator, advances the task state
machine, and returns the next head command:

- SLEWING: an absolute move, wide, to the assignment's bearing (the target was never seen);
- SEARCHING: after a slew, a small pattern of absolute moves around the assignment's bearing.
  After losing a target it was enhancing, the LEA first widens *in place* (an absolute move to
  the search zoom at the current pan and tilt), and only when that frame does not show it either
  does the pattern start around the bearing it was last seen at. The stale bearing is used only
  for a target that is really lost: centring a target that is off-centre or cut by the border is
  the policy's job, not the search's (re-centring with absolute moves would solve every static
  target for any policy, even one that never pans or tilts);
- ENHANCING: the policy's (type, duration) action as a velocity-with-duration command; a frame
  that misses the target is waited out with a short STAY, up to ``lost_after`` frames;
- DONE / LOST / FAILED / IDLE: nothing (the head holds still, keeping an enhanced view).

``runtime.LeaRuntime`` calls ``step`` when the previous command has finished, and ``watch`` on
every frame before that (the success rule counts every frame of the camera), in lea_node and in
evaluation alike; commands are ``ptz_common.command.HeadCommand`` (the PtzCommand mirror).
"""
from __future__ import annotations

import copy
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
from .state import Context, Observation, StateBuilder, picture_speeds, zoom_fraction
from .task import ACTIVE, TaskConfig, TaskMachine, TaskSpec, TaskState
from .tracker import MAX_PREDICT, TargetTracker


# Named search patterns (lea_node's ``search_pattern``). 'wide' sweeps out to 1.2 search views
# from the bearing, each point once; 'centred' stays closer and comes back to the bearing after
# the near points, for a target that is where it should be but hidden (behind a building, a
# planner's bearing errs by a fraction of a degree) more often than far from it.
SEARCH_PATTERNS = {
    'wide': ((0.0, 0.0), (-0.6, 0.0), (0.6, 0.0), (0.0, -0.6), (0.0, 0.6), (-1.2, 0.0),
             (1.2, 0.0), (-0.6, -0.6)),
    'centred': ((0.0, 0.0), (-0.3, 0.0), (0.3, 0.0), (0.0, 0.0), (-0.6, 0.0), (0.6, 0.0),
                (0.0, -0.5), (0.0, 0.5)),
}


BUDGETS = ('all', 'policy')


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
    # search view's hfov / vfov; the first is the bearing itself (SEARCH_PATTERNS['wide']).
    search_pattern: tuple[tuple[float, float], ...] = SEARCH_PATTERNS['wide']
    miss_wait: float = 0.2           # s: a STAY while the target is briefly missing
    # s: how far past its last sighting a lost moving target's apparent motion is followed by
    # the search (0: the pattern stays around where it was lost).
    search_follow: float = 0.0
    # s: a search point the head already points at is watched this long, the head keeping pace
    # with where the target is predicted to move (a target behind a building comes out where
    # its motion takes it); 0: every search step moves on to the next point.
    search_dwell: float = 0.0
    # What max_steps counts: 'all' commands of the task (slews, search moves, the STAYs that wait
    # out a missing target, the policy's actions), or only the 'policy' actions (the paper's
    # budget is the LEA's actions; the search keeps search_steps, a miss lost_after).
    budget: str = 'all'
    widen_ratio: float = 1.05        # lost while zoomed in beyond this x the search zoom: widen in place first

    def validate(self) -> None:
        self.task.validate()
        self.comparator.validate()
        if not self.search_pattern:
            raise ValueError('search_pattern must have at least one point')
        if not (math.isfinite(self.search_dwell) and self.search_dwell >= 0):
            raise ValueError(f'search_dwell must be >= 0 s, got {self.search_dwell}')
        if not (math.isfinite(self.search_follow) and self.search_follow >= 0):
            raise ValueError(f'search_follow must be >= 0 s, got {self.search_follow}')
        if self.budget not in BUDGETS:
            raise ValueError(f'budget must be one of {BUDGETS}, got {self.budget!r}')
        if not 0 < self.slew_tolerance < 1:
            raise ValueError(f'slew_tolerance must be in (0, 1), got {self.slew_tolerance}')


def search_view(head: HeadState, distance: float, cfg: ExecutorConfig) -> tuple[float, float, float]:
    """(zoom, hfov, vfov) used for slewing and searching: the widest view unless the
    assignment says how far the target is (``distance``, m; NaN: unknown), then just enough zoom
    for the detector to see it (a far target is below the detection threshold at 1x), but no
    narrower than search_min_hfov so that the bearing's error stays inside the picture."""
    c = cfg
    optics = HeadModel.from_state(head).optics
    zoom = c.search_zoom
    if not zoom:
        zoom = head.zoom_limits[0]
        if math.isfinite(distance) and distance > 0:
            # Capped below pi: a very close target simply gets the widest view.
            vfov = min((c.search_object_height / distance) / c.search_frame_fraction,
                       0.999 * math.pi)
            # The hfov whose vfov that is (the aspect ratio is zoom-independent).
            zoom = optics.zoom_for_hfov(2 * math.atan(math.tan(vfov / 2) * optics.aspect_ratio))
        zoom = min(zoom, optics.zoom_for_hfov(c.search_min_hfov))
    zoom = min(max(zoom, head.zoom_limits[0]), head.zoom_limits[1])
    return zoom, optics.hfov(zoom), optics.vfov(zoom)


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
    streak: int = 0                  # consecutive frames at >= success_threshold (success rule)
    confirm_frames: int = 0          # frames the success rule needs
    truth_id: int = NO_ID            # of the matched detection: scoring in evaluation only


class LocalExecutor:
    def __init__(self, policy: Policy, space: ActionSpace, cfg: ExecutorConfig = ExecutorConfig()):
        cfg.validate()
        self.policy, self.space, self.cfg = policy, space, cfg
        self.machine = TaskMachine(cfg.task)
        self.comparator = FeatureComparator(cfg.comparator)
        self.tracker = TargetTracker(self.comparator)
        self.builder = StateBuilder()
        self.last_action = LeaAction(ActionType.STAY, space.durations[0])
        self._search_anchor: tuple[float, float] | None = None
        self._search_index = 0
        self._widen = False      # lost while enhancing: the next search move widens in place
        self._dwelt = False      # the search has watched the point it last moved to
        self._policy_acted = False   # the command just made is the policy's action

    @property
    def query(self) -> TargetQuery | None:
        return self.tracker.query

    @property
    def match(self) -> Match | None:
        return self.tracker.match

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
        self._search_anchor = None
        self._search_index = 0
        self._widen = False
        self._dwelt = False
        self.tracker.start(spec, head, confirmed=self._confirmed_other(spec))
        if spec is None:
            self.machine.clear()
            return self.status('no task')
        match = self.tracker.find(detections, head)
        self.machine.start(spec, match is not None, match.detection.confidence if match else 0.0)
        return self.status()

    def _confirmed_other(self, spec: TaskSpec | None) -> TargetTracker | None:
        """A copy of the tracker of the task just confirmed DONE, when ``spec`` is another
        target (``TargetTracker.start``)."""
        task = self.machine.task
        if (spec is None or task is None or task.state != TaskState.DONE
                or task.spec.target_id == spec.target_id):
            return None
        return copy.copy(self.tracker)

    # ---- one decision -------------------------------------------------------------------
    def step(self, detections: list[Detection], head: HeadState) -> tuple[HeadCommand | None, Status]:
        """Perceive the frame, update the task, and return the next command (None = hold)."""
        if self.machine.task is None or self.state not in ACTIVE:
            return None, self.status()
        before = self.state
        match = self.tracker.find(detections, head)
        seen = match is not None
        conf = match.detection.confidence if seen else 0.0
        reached = before == TaskState.SLEWING and self._pointing_at_target(head)
        state = self.machine.observe(seen, conf, reached)
        if state == TaskState.SEARCHING and self._search_anchor is None:
            # After a slew this is the assignment's bearing; after losing the target, where its
            # motion since it was last seen takes it (used only once widening in place has not
            # found it again).
            q = self.tracker.predict(head.stamp)
            self._search_anchor = (q.bearing, q.elevation) if q.has_position else (head.yaw, head.tilt)
            self._search_index = 0
            self._dwelt = False
            self._widen = before == TaskState.ENHANCING
            self.tracker.widen()
        if state != TaskState.SEARCHING:
            self._search_anchor = None
            self._widen = False
        self._policy_acted = False
        cmd = self._command(state, head)
        if cmd is not None:
            # The budget is checked on the next observation, so the last action still counts.
            self.machine.acted(self.cfg.budget == 'all' or self._policy_acted)
        return cmd, self.status()

    def watch(self, detections: list[Detection], head: HeadState) -> bool:
        """A frame taken while the previous command runs: find the target without following it
        and count the frame for the success rule. True when that made the task DONE."""
        if self.machine.task is None or self.state not in ACTIVE:
            return False
        match = self.tracker.peek(detections, head)
        conf = match.detection.confidence if match is not None else 0.0
        return self.machine.watch(match is not None, conf) == TaskState.DONE

    def _search_view(self, head: HeadState) -> tuple[float, float, float]:
        spec = self.spec
        return search_view(head, spec.distance if spec is not None else math.nan, self.cfg)

    def _pointing_at_target(self, head: HeadState) -> bool:
        q = self.tracker.predict(head.stamp)
        if not q.has_position:
            return True
        zoom, _, _ = self._search_view(head)
        return self._at(head, *head.aim(q.bearing, q.elevation), zoom)

    def _command(self, state: TaskState, head: HeadState) -> HeadCommand | None:
        if state == TaskState.SLEWING:
            zoom, _, _ = self._search_view(head)
            q = self.tracker.lead(head)       # where a moving target will be when the head is
            pan, tilt = head.aim(q.bearing, q.elevation)
            self._set_last(LeaAction(ActionType.STAY, self.space.durations[-1]))
            return HeadCommand.absolute(pan, tilt, zoom)
        if state == TaskState.SEARCHING:
            zoom, hfov, vfov = self._search_view(head)
            self._set_last(LeaAction(ActionType.ZOOM_OUT, self.space.durations[-1]))
            if self._widen:
                # Lost while zoomed in: first zoom out where the head points. A target that
                # only left a narrow view is back in the picture, wherever it sits in it.
                self._widen = False
                if head.zoom > zoom * self.cfg.widen_ratio:
                    return HeadCommand.absolute(head.pan, head.tilt, zoom)
            if self.cfg.search_dwell > 0 and not self._dwelt:
                # Each point is watched once the head is there; a point that moved on with the
                # prediction while the head went to it is aimed at again (search_steps bound it).
                k = max(self._search_index - 1, 0)
                pan, tilt = self._search_point(head, k, hfov, vfov)
                self._search_index = k + 1
                if self._at(head, pan, tilt, zoom):
                    self._dwelt = True
                    rate_b, rate_e = self._predicted_rate(head)
                    return HeadCommand.velocity(rate_b, rate_e, 0.0, self.cfg.search_dwell)
                return HeadCommand.absolute(pan, tilt, zoom)
            self._dwelt = False
            pan, tilt = self._search_point(head, self._search_index, hfov, vfov)
            self._search_index += 1
            return HeadCommand.absolute(pan, tilt, zoom)
        if state == TaskState.ENHANCING:
            if self.match is None:
                action = LeaAction(ActionType.STAY, self.cfg.miss_wait)
            else:
                obs = Observation.from_detection(self.match.detection,
                                                 zoom_fraction(head.zoom, head.zoom_limits))
                action = self.policy.act(self.builder.build(obs, self.context(head)), head)
                self.builder.record(action)
                self._policy_acted = True
            self._set_last(action)
            v = self.space.velocity(action, head.hfov)
            pr, tr, zr = v.rates(head, self.tracker.apparent_rate())
            return HeadCommand.velocity(pr, tr, zr, v.duration)
        return None

    def _search_point(self, head: HeadState, k: int, hfov: float, vfov: float) -> tuple[float, float]:
        """(pan, tilt) of the search pattern's k-th point around the search's bearing."""
        dp, dt = self.cfg.search_pattern[k % len(self.cfg.search_pattern)]
        b, e = self._search_anchor
        # Never seen yet and moving: the pattern follows where its velocity takes it; lost while
        # moving (search_follow): where its apparent motion takes it.
        if self.tracker.moving_unseen or (self.cfg.search_follow > 0 and self.tracker.moving_lost):
            q = self.tracker.lead(head, self._follow_horizon())
            b, e = q.bearing, q.elevation
        return head.aim(b + dp * hfov, e + dt * vfov)

    def _follow_horizon(self) -> float:
        """s past the last sighting that the search follows the target's predicted motion."""
        return self.cfg.search_follow if self.tracker.moving_lost else MAX_PREDICT

    def _at(self, head: HeadState, pan: float, tilt: float, zoom: float) -> bool:
        """The head is still at (pan, tilt, zoom), within the slew tolerance."""
        err = angle_between(head.yaw, head.tilt, wrap(head.mount_yaw + pan), tilt)
        return (not head.moving and err <= self.cfg.slew_tolerance * head.hfov
                and abs(math.log(head.zoom / zoom)) < 0.05)

    def _predicted_rate(self, head: HeadState) -> tuple[float, float]:
        """(bearing, elevation) rad/s the search's prediction of the target moves at now,
        within the head's top rates."""
        horizon = self._follow_horizon()
        q0 = self.tracker.predict(head.stamp, horizon)
        q1 = self.tracker.predict(head.stamp + 0.5, horizon)
        if q0 is None or not (q0.has_position and q1.has_position):
            return 0.0, 0.0
        rb = wrap(q1.bearing - q0.bearing) / 0.5
        re = (q1.elevation - q0.elevation) / 0.5
        return (min(max(rb, -head.max_pan_rate), head.max_pan_rate),
                min(max(re, -head.max_tilt_rate), head.max_tilt_rate))

    def context(self, head: HeadState) -> Context:
        """The inputs beside the box (``state.Context``) on the frame just found."""
        det = self.match.detection if self.match is not None else None
        spec = self.spec
        rate_b, rate_e = self.tracker.apparent_rate()
        pan_speed, tilt_speed = picture_speeds(head.hfov, head.vfov, head.max_pan_rate,
                                               head.max_tilt_rate, self.space.cfg)
        # Bearing grows to the left and elevation upwards; the picture's x grows to the right
        # and y downwards.
        return Context(hfov=head.hfov, pan_speed=pan_speed, tilt_speed=tilt_speed,
                       vehicle=det is not None and det.class_name == 'vehicle',
                       distance=spec.distance if spec is not None else math.nan,
                       unseen_for=self.tracker.gap, x_rate=-rate_b / head.hfov,
                       y_rate=-rate_e / head.vfov)

    def _set_last(self, action: LeaAction) -> None:
        self.last_action = action

    def status(self, message: str | None = None) -> Status:
        t = self.machine.task
        if t is None:
            return Status(state=TaskState.IDLE, max_steps=self.cfg.task.max_steps,
                          confirm_frames=self.cfg.task.confirm_frames, message=message or 'idle')
        det = self.match.detection if self.match is not None else None
        text = message or t.message
        if message is None and t.state in ACTIVE and t.streak > 0:
            # LeaStatus has no streak field: the message says how far the success rule is.
            text += (f' [success rule: {t.streak}/{self.cfg.task.confirm_frames} frames >= '
                     f'{self.cfg.task.success_threshold:g}]')
        return Status(
            state=t.state, target_id=t.spec.target_id,
            track_id=self.query.track_id if self.query else NO_ID,
            decision_step=t.spec.decision_step, confidence=t.confidence,
            start_confidence=t.start_confidence, best_confidence=t.best_confidence,
            steps=t.steps, max_steps=self.cfg.task.max_steps,
            last_action_type=int(self.last_action.type),
            last_action_duration=self.last_action.duration, message=text,
            streak=t.streak, confirm_frames=self.cfg.task.confirm_frames,
            # Copied for evaluation's scoring (right target or a distractor); nothing decides on it.
            truth_id=det.truth_id if det is not None else NO_ID)
