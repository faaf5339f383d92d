r"""The life of one LEA task (LeaStatus.STATE_*):

    IDLE --assignment--> ENHANCING            target already in view
                     \-> SLEWING -> SEARCHING -> ENHANCING -> DONE   the success rule confirms it
                                        |           |
                                        v           +-> SEARCHING   out of view for lost_after frames
                                      LOST          +-> FAILED      max_steps actions spent
    (search_steps spent without finding it)

Out of view with a bearing (the paper's figures 10-11: an idle camera sent to a neighbour's
target), the LEA first slews to that bearing, then searches, then enhances. Without a bearing it
searches where it is. DONE, LOST and FAILED hold until the next assignment.

DONE is the workspace's one success rule (``ptz_common.success.SuccessRule``): the matched
target's *observed* confidence is >= ``success_threshold`` on ``confirm_frames`` consecutive frames
the LEA decides on (the settled frames the runtime hands the executor); a frame in which the
comparator does not find the target resets the streak. The frame a task starts on is counted
once, by the first ``observe`` (the runtime always decides on the frame it assigns on).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from ptz_common.assignment import Assignment
from ptz_common.head import HeadState
from ptz_common.success import CONFIRM_FRAMES, DONE_CONFIDENCE, SuccessRule


class TaskState(IntEnum):
    IDLE = 0
    SLEWING = 1
    SEARCHING = 2
    ENHANCING = 3
    DONE = 4
    LOST = 5
    FAILED = 6


TERMINAL = frozenset({TaskState.DONE, TaskState.LOST, TaskState.FAILED})
ACTIVE = frozenset({TaskState.SLEWING, TaskState.SEARCHING, TaskState.ENHANCING})


@dataclass(frozen=True)
class TaskSpec:
    """One assignment to this camera (an Assignment message, ROS-free)."""
    target_id: int                       # global target id; NO_ID in standalone mode
    decision_step: int = 0
    feature: np.ndarray | None = None    # appearance feature from the GPA, None if unknown
    bearing: float = math.nan            # rad, world yaw from this mount to the target
    elevation: float = math.nan          # rad
    distance: float = math.nan           # m, mount to target (from the GPA's fused position)
    locked: bool = False                 # the GPA repeats an earlier task of this camera
    class_name: str = ''
    velocity: tuple[float, float] = (0.0, 0.0)   # m/s, the GPA's ground velocity of the target
    stamp: float = math.nan              # s, when bearing, distance and velocity held (the
                                         # decision's stamp); NaN: unknown, nothing is predicted

    @property
    def has_bearing(self) -> bool:
        return math.isfinite(self.bearing) and math.isfinite(self.elevation)


def spec_from_assignment(a: Assignment, decision_step: int, head: HeadState | None,
                         stamp: float = math.nan) -> TaskSpec | None:
    """The task of this camera's row of a planner decision, or None for NO_TARGET (go idle).

    The bearing, elevation, class and velocity are the planner's (NaN / '' / (0, 0) where it
    does not know them); ``stamp`` is the decision's, the instant they describe.
    The distance is the planner's (from this camera's mount to the fused position); an
    assignment with a position but no distance gets it from the mount the head state reports
    (NaN without a position, or without a distance before the first state).
    """
    if a.idle:
        return None
    distance = a.distance
    if not math.isfinite(distance):
        distance = a.distance_from(head.mount_position) if head is not None else math.nan
    return TaskSpec(target_id=int(a.target_id), decision_step=int(decision_step),
                    feature=a.feature, bearing=a.bearing if a.has_bearing else math.nan,
                    elevation=a.elevation if a.has_bearing else math.nan, distance=distance,
                    locked=bool(a.locked), class_name=a.class_name,
                    velocity=tuple(float(v) for v in a.velocity) if a.position_known else (0.0, 0.0),
                    stamp=float(stamp))


@dataclass(frozen=True)
class TaskConfig:
    success_threshold: float = DONE_CONFIDENCE   # the paper's VERA threshold (success rule)
    confirm_frames: int = CONFIRM_FRAMES       # consecutive frames at it that make DONE
    max_steps: int = 40              # actions per task (all phases) before FAILED
    search_steps: int = 8            # search actions before LOST
    lost_after: int = 3              # consecutive frames without the target before re-searching
    max_slew_steps: int = 6          # slew commands without reaching the bearing before searching

    @property
    def rule(self) -> SuccessRule:
        """The success rule; building it validates its two values (their one check)."""
        return SuccessRule(success_threshold=self.success_threshold,
                           confirm_frames=self.confirm_frames)

    def validate(self) -> None:
        _ = self.rule
        for name in ('max_steps', 'search_steps', 'lost_after', 'max_slew_steps'):
            if getattr(self, name) < 1:
                raise ValueError(f'{name} must be >= 1, got {getattr(self, name)}')


@dataclass
class Task:
    spec: TaskSpec
    state: TaskState
    start_confidence: float = 0.0
    confidence: float = 0.0
    best_confidence: float = 0.0
    steps: int = 0
    search_count: int = 0
    slew_count: int = 0
    misses: int = 0
    streak: int = 0                  # consecutive observed frames at >= success_threshold
    seen_ever: bool = False
    message: str = ''
    history: list = field(default_factory=list)


class TaskMachine:
    def __init__(self, cfg: TaskConfig = TaskConfig()):
        cfg.validate()
        self.cfg = cfg
        self.rule = cfg.rule
        self.task: Task | None = None

    @property
    def state(self) -> TaskState:
        return TaskState.IDLE if self.task is None else self.task.state

    def clear(self) -> None:
        self.task = None

    def start(self, spec: TaskSpec, seen: bool, confidence: float) -> Task:
        """A new task on the frame the assignment arrives with. That frame only chooses the
        first phase; the first ``observe`` (on the same frame) counts it for the success rule."""
        conf = confidence if seen else 0.0
        if seen:
            state, msg = TaskState.ENHANCING, 'target in view'
        elif spec.has_bearing:
            state, msg = TaskState.SLEWING, 'target out of view: slewing to its bearing'
        else:
            state, msg = TaskState.SEARCHING, 'target out of view and no bearing: searching here'
        self.task = Task(spec=spec, state=state, start_confidence=conf, confidence=conf,
                         best_confidence=conf, seen_ever=seen, message=msg)
        return self.task

    def _set(self, state: TaskState, message: str) -> None:
        self.task.state = state
        self.task.message = message
        self.task.history.append((self.task.steps, state))

    def _check_done(self) -> bool:
        t = self.task
        if self.rule.confirmed(t.streak):
            self._set(TaskState.DONE, f'confidence {t.confidence:.3f}: >= {self.rule.success_threshold} on '
                                      f'{t.streak} consecutive frames')
            return True
        return False

    def observe(self, seen: bool, confidence: float = 0.0, slew_reached: bool = False) -> TaskState:
        """Fold in one frame's perception: was the target found, how confident, is the head at
        the bearing it was sent to."""
        t = self.task
        if t is None or t.state not in ACTIVE:
            return self.state
        t.confidence = confidence if seen else 0.0
        # The success rule: a frame without the target (confidence 0) resets the streak.
        t.streak = int(self.rule.update(int(t.streak), float(t.confidence)))
        if seen:
            t.best_confidence = max(t.best_confidence, confidence)
            t.misses = 0
            if not t.seen_ever:
                t.seen_ever = True
            if self._check_done():
                return t.state
            if t.state != TaskState.ENHANCING:
                self._set(TaskState.ENHANCING, 'target found')
        elif t.state == TaskState.ENHANCING:
            t.misses += 1
            if t.misses >= self.cfg.lost_after:
                t.search_count = 0
                self._set(TaskState.SEARCHING, f'target out of view for {t.misses} frames: searching')
        elif t.state == TaskState.SLEWING:
            if slew_reached or t.slew_count >= self.cfg.max_slew_steps:
                self._set(TaskState.SEARCHING, 'at the bearing: searching' if slew_reached
                          else 'slew did not reach the bearing: searching')
        elif t.state == TaskState.SEARCHING and t.search_count >= self.cfg.search_steps:
            self._set(TaskState.LOST, f'not found in {t.search_count} search steps')
            return t.state
        if t.steps >= self.cfg.max_steps and t.state in ACTIVE:
            self._set(TaskState.FAILED, f'step budget of {self.cfg.max_steps} spent, best confidence '
                                        f'{t.best_confidence:.3f}')
        return t.state

    def watch(self, seen: bool, confidence: float = 0.0) -> TaskState:
        """Fold in a frame taken while the previous command still runs (no decision on it): the
        success rule counts every frame of the camera, so it may make the task DONE; the phase
        and the miss count change only on decision frames (``observe``)."""
        t = self.task
        if t is None or t.state not in ACTIVE:
            return self.state
        t.confidence = confidence if seen else 0.0
        t.streak = int(self.rule.update(int(t.streak), float(t.confidence)))
        if seen:
            t.best_confidence = max(t.best_confidence, confidence)
            self._check_done()
        return t.state

    def acted(self, budget: bool = True) -> None:
        """Count one command issued for the task: against ``max_steps`` when ``budget``, and
        always against the search's and the slew's own limits."""
        t = self.task
        if t is None or t.state not in ACTIVE:
            return
        if budget:
            t.steps += 1
        if t.state == TaskState.SEARCHING:
            t.search_count += 1
        elif t.state == TaskState.SLEWING:
            t.slew_count += 1
