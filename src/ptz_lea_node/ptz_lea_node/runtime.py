"""One camera's LEA over time, ROS-free: the rules lea_node runs, and evaluation with it.

``LocalExecutor`` takes one decision on one frame. ``LeaRuntime`` decides *when* it may, and
what happens between decisions:

- **Assignments.** A planner decision replaces the running task unless it repeats it (same
  target, and locked, or the task still running, or the same decision step: paper figure 4,
  a busy LEA keeps its task). NO_TARGET ends the task: idle, and the head is stopped.
- **Every frame counts.** Frames before that are watched, not decided on: the success rule
  counts every frame of the camera, so a task may become DONE during a move, which then stops.
- **Readiness.** A decision is taken on a frame that shows the previous command finished, so
  the policy sees the kind of settled frame it was trained on: after a velocity command, a frame
  and a head state stamped at or after its end plus ``settle_time``, with the head still; after
  an absolute move, a still head in a state stamped ``settle_time`` or more after the command's
  frame (the move had time to start) and a frame no older than that state, or ``slew_timeout``.
- **Keep-alive.** A running velocity move is re-sent with its remaining duration every
  ``keepalive_period`` (PtzCommand's deadman convention: the receivers stop a move after 0.5 s
  without a command).
- **Patrol.** Once a task has ended (DONE, LOST, FAILED) or the planner sent NO_TARGET, the
  head goes back to the camera's patrol pose (``patrol``: 'start', the pose of the first head
  state, i.e. the wide start view; 'fixed', ``patrol_pan``/``patrol_tilt``/``patrol_zoom``; 'off',
  the head holds where the task left it), so that the other targets come back into the picture;
  a new task from there or on the way starts from wherever the head is.
- **Standalone.** With no planner heard for ``standalone_timeout``, the LEA picks the
  lowest-confidence unhandled detection itself (``standalone.StandalonePicker``), holds an
  enhanced view for ``standalone_hold``, and returns to its home view (the wide view it had
  when standalone mode began). Any planner message ends standalone mode.

Two clocks, both passed in so that the rules are testable without I/O: ``stamp`` is the time a
frame or a head state was taken (header stamps: sim time or the camera's clock), ``now`` is the
caller's monotonic clock (timeouts, hold, keep-alive). Evaluation passes sim time for both.
The runtime returns commands and log lines; the caller sends and prints them.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ptz_common.assignment import AssignmentSet
from ptz_common.command import MODE_VELOCITY, HeadCommand
from ptz_common.detection import Detection
from ptz_common.head import STATUS_OK, HeadState

from .executor import LocalExecutor, Status
from .standalone import StandalonePicker
from .task import TERMINAL, TaskState, spec_from_assignment

# Stamps travel as integer nanoseconds and sums of float seconds round: a frame stamped within
# a microsecond of the moment a command ends counts as after it.
STAMP_TOLERANCE = 1e-6
MODE_GPA, MODE_STANDALONE = 'gpa', 'standalone'
PATROL_MODES = ('start', 'fixed', 'off')


@dataclass(frozen=True)
class RuntimeConfig:
    settle_time: float = 0.2           # s after a velocity command's end before deciding again
    keepalive_period: float = 0.15     # s between re-sends of a running velocity move; 0 = off
    keepalive_min: float = 0.05        # s: a move with less left than this is not re-sent
    slew_timeout: float = 45.0         # s an absolute move may take
    standalone: bool = True            # enhance by itself when no planner is heard
    standalone_timeout: float = 5.0    # s without assignments before standalone mode
    standalone_hold: float = 2.0       # s to keep an enhanced view in standalone mode
    patrol: str = 'off'                # after a task: 'start' pose, 'fixed' pose, or 'off'
    patrol_pan: float = 0.0            # rad, the 'fixed' patrol pose
    patrol_tilt: float = 0.0           # rad
    patrol_zoom: float = 1.0           # magnification

    def validate(self) -> None:
        problems = []
        if self.patrol not in PATROL_MODES:
            problems.append(f'patrol {self.patrol!r} is not one of {PATROL_MODES}')
        if not all(map(math.isfinite, (self.patrol_pan, self.patrol_tilt, self.patrol_zoom))) \
                or not self.patrol_zoom > 0:
            problems.append('patrol_pan and patrol_tilt must be finite and patrol_zoom > 0, got '
                            f'{self.patrol_pan}, {self.patrol_tilt}, {self.patrol_zoom}')
        for name in ('settle_time', 'keepalive_period', 'keepalive_min', 'standalone_hold'):
            if not getattr(self, name) >= 0:
                problems.append(f'{name} must be >= 0, got {getattr(self, name)}')
        for name in ('slew_timeout', 'standalone_timeout'):
            if not getattr(self, name) > 0:
                problems.append(f'{name} must be > 0, got {getattr(self, name)}')
        if problems:
            raise ValueError('; '.join(problems))


@dataclass(frozen=True)
class FrameResult:
    commands: tuple[HeadCommand, ...] = ()   # to send, in order
    report: bool = False                     # the status changed: publish it now


@dataclass(frozen=True)
class Wait:
    """What the previous command waits for before the next decision."""
    kind: str          # 'velocity' | 'absolute'
    stamp: float       # velocity: end + settle; absolute: the frame stamp it was sent on


class LeaRuntime:
    def __init__(self, executor: LocalExecutor, camera_id: str, cfg: RuntimeConfig = RuntimeConfig(),
                 picker: StandalonePicker | None = None, now: float = 0.0):
        cfg.validate()
        if cfg.standalone and picker is None:
            raise ValueError('standalone mode needs a StandalonePicker')
        self.lea, self.camera_id, self.cfg, self.picker = executor, camera_id, cfg, picker
        self.head: HeadState | None = None
        self.head_waiting = ''             # why the head's driver has no pose to give yet
        self.wait: Wait | None = None
        self.keepalive: tuple[HeadCommand, float, float] | None = None  # (move, sent, last re-send)
        self.pending = None                # (TaskSpec | None, decision_step) not yet applied
        self.current_step: int | None = None   # decision step of the task being run
        self.planner_heard: float | None = None
        self.started = now
        self.mode = MODE_GPA
        self.home: HeadCommand | None = None
        self.terminal_since: float | None = None
        self.patrol_pose: tuple[float, float, float] | None = (
            (cfg.patrol_pan, cfg.patrol_tilt, cfg.patrol_zoom) if cfg.patrol == 'fixed' else None)
        self.patrol_due = False            # a task ended: the head goes back to patrol
        self.events: list[tuple[str, str]] = []   # (level, text) for the caller's log

    # ---- inputs ------------------------------------------------------------------------
    def on_state(self, head: HeadState) -> bool:
        """A head state (its ``stamp`` is when it was read); False, keeping the previous state,
        for one whose driver says it has no pose yet (STALE or FAULT with pan, tilt or zoom
        unknown: a driver before its first reading, a port that cannot be opened), which is
        what the driver should say then, not bad input. Raises ValueError, keeping the previous
        state, for one that cannot be used to aim or to cast rays."""
        if head.status != STATUS_OK and not all(map(math.isfinite, (head.pan, head.tilt, head.zoom))):
            self.head_waiting = head.status_message or f'status {head.status}'
            return False
        head.validate()
        _ = head.limits   # building HeadLimits checks them: ordered, zoom_min > 0, rates > 0
        self.head, self.head_waiting = head, ''
        if self.patrol_pose is None and self.cfg.patrol == 'start':
            self.patrol_pose = (head.pan, head.tilt, head.zoom)
        return True

    @property
    def head_stamp(self) -> float:
        return -math.inf if self.head is None else self.head.stamp

    def heard_planner(self, now: float) -> None:
        """The planner is alive (also for a message that could not be used)."""
        self.planner_heard = now

    def on_assignments(self, decision: AssignmentSet, now: float) -> None:
        """A planner decision; applied on the next frame."""
        self.heard_planner(now)
        rows = decision.for_camera(self.camera_id)
        if len(rows) > 1:
            self._log('error', f'/gpa/assignments step {decision.decision_step} has {len(rows)} '
                               f'rows for {self.camera_id}; using the first')
        spec = (spec_from_assignment(rows[0], decision.decision_step, self.head, decision.stamp)
                if rows else None)
        if self.mode == MODE_STANDALONE:
            self._log('info', 'GPA heard: leaving standalone mode')
            self.mode = MODE_GPA
            self.current_step = None
        self.pending = (spec, int(decision.decision_step))

    def on_frame(self, stamp: float, detections: list[Detection], now: float) -> FrameResult:
        """One frame's detections (with rays and features, ``perception.annotate``): apply a
        pending assignment, run standalone mode, and decide if the previous command is done."""
        if self.head is None:
            return FrameResult()   # no pose yet: rays, commands and limits are unknown
        cmds: list[HeadCommand] = []
        report = self._apply_assignment(detections, cmds)
        self._standalone(detections, stamp, now, cmds)
        if not self._take_ready(stamp):
            before = self.lea.state
            if self.lea.watch(detections, self.head):
                # The success rule held on frames taken during the move: the task is done, and
                # the head stops where it is instead of zooming on past what the rule needed.
                self._stop(cmds)
                self.patrol_due = True
                st = self.lea.status()
                self._log('info', f'target {st.target_id}: {before.name} -> DONE between decisions, '
                                  f'confidence {st.confidence:.3f}: {st.message}')
                report = True
            self._patrol(stamp, now, cmds)
            return FrameResult(tuple(cmds), report)
        before = self.lea.state
        cmd, status = self.lea.step(detections, self.head)
        if cmd is not None:
            self._send(cmd, stamp, now, cmds)
        if status.state != before:
            self.patrol_due = self.patrol_due or status.state in TERMINAL
            self._log('info', f'target {status.target_id}: {before.name} -> {status.state.name} '
                              f'after {status.steps} steps, confidence {status.confidence:.3f} '
                              f'(start {status.start_confidence:.3f}): {status.message}')
        self._patrol(stamp, now, cmds)
        return FrameResult(tuple(cmds), True)

    def _patrol(self, stamp: float, now: float, cmds: list[HeadCommand]) -> None:
        """Back to the patrol pose once a task has ended, in planner mode (standalone mode has
        its own home view), unless the head has not been commanded since."""
        if not self.patrol_due or self.mode != MODE_GPA or self.pending is not None:
            return
        self.patrol_due = False
        if self.cfg.patrol == 'off' or self.patrol_pose is None:
            return
        pan, tilt, zoom = self.patrol_pose
        lim = self.head.limits
        zoom = lim.clamp_zoom(zoom)
        self._send(HeadCommand.absolute(lim.clamp_pan(pan), lim.clamp_tilt(tilt), zoom), stamp, now, cmds)
        self._log('info', f'task over: back to the patrol pose ({pan:.3f}, {tilt:.3f}, {zoom:.2f})')

    def tick(self, now: float) -> list[HeadCommand]:
        """Re-send a running velocity move with its remaining duration, so that a move longer
        than the receivers' deadman (0.5 s) is not cut."""
        if self.keepalive is None:
            return []
        cmd, sent, last = self.keepalive
        if now - last < self.cfg.keepalive_period:
            return []
        remaining = cmd.duration - (now - sent)
        if remaining < self.cfg.keepalive_min:
            self.keepalive = None
            return []
        self.keepalive = (cmd, sent, now)
        return [dataclasses.replace(cmd, duration=remaining)]

    # ---- readiness -----------------------------------------------------------------------
    def ready(self, stamp: float) -> bool:
        """Would a frame stamped ``stamp`` (with the latest head state) be decided on?"""
        w = self.wait
        if w is None:
            return True
        if self.head is None:
            return False
        still = not self.head.moving
        if w.kind == 'velocity':
            t = w.stamp - STAMP_TOLERANCE
            return stamp >= t and self.head_stamp >= t and still
        started = w.stamp + self.cfg.settle_time - STAMP_TOLERANCE
        return ((self.head_stamp >= started and still and stamp >= self.head_stamp - STAMP_TOLERANCE)
                or stamp >= w.stamp + self.cfg.slew_timeout)

    def wait_until(self) -> float | None:
        """The earliest stamp a decision could be taken at (None: now); an absolute move may
        need longer, until the head is still."""
        w = self.wait
        if w is None:
            return None
        return w.stamp if w.kind == 'velocity' else w.stamp + self.cfg.settle_time

    def _take_ready(self, stamp: float) -> bool:
        ok = self.ready(stamp)
        if ok:
            self.wait = None
        return ok

    # ---- rules ---------------------------------------------------------------------------
    def _apply_assignment(self, dets: list[Detection], cmds: list[HeadCommand]) -> bool:
        if self.pending is None:
            return False
        spec, step = self.pending
        self.pending = None
        cur = self.lea.spec
        if spec is None:
            if cur is None:
                return False
            self._log('info', f'assignment step {step}: no target, going idle')
            self.lea.assign(None, dets, self.head)
            self._stop(cmds)
            self.patrol_due = True
            return True
        same = cur is not None and cur.target_id == spec.target_id
        if same and (spec.locked or self.lea.state not in TERMINAL or step == self.current_step):
            return False  # the planner repeats the running task: it keeps its target
        if same and self.lea.state == TaskState.DONE:
            # The target it confirmed, sent again: held, not restarted. A restart would only
            # confirm it again a few frames later, and each such "finish" would call for another
            # decision (a planner that re-sends a done target spun through its steps so).
            # A LOST or FAILED task does restart: that is a retry.
            if step != self.current_step:
                self._log('info', f'assignment step {step}: target {spec.target_id} is DONE '
                                  'already; holding it')
                self.current_step = step
            return False
        self.current_step = step
        self.wait = None
        self.patrol_due = False
        st = self.lea.assign(spec, dets, self.head)
        self._log('info', f'assignment step {step}: target {spec.target_id} -> {st.state.name}')
        return True

    def _standalone(self, dets: list[Detection], stamp: float, now: float,
                    cmds: list[HeadCommand]) -> None:
        cfg = self.cfg
        if not cfg.standalone:
            return
        if self.mode == MODE_GPA:
            heard = self.planner_heard if self.planner_heard is not None else self.started
            if now - heard < cfg.standalone_timeout:
                return
            self.mode = MODE_STANDALONE
            h = self.head
            self.home = HeadCommand.absolute(h.pan, h.tilt, h.zoom_min)
            self._log('info', f'no assignment for {cfg.standalone_timeout} s: standalone mode')
        state = self.lea.state
        if state in TERMINAL:
            if self.terminal_since is None:
                self.terminal_since = now
                self._remember_target()
            if now - self.terminal_since >= cfg.standalone_hold and self._take_ready(stamp):
                self.lea.assign(None, dets, self.head)
                self.terminal_since = None
                self._send(self.home, stamp, now, cmds)   # back to the wide home view
            return
        self.terminal_since = None
        if state == TaskState.IDLE and self._take_ready(stamp):
            det = self.picker.pick(dets)
            if det is not None:
                st = self.lea.assign(self.picker.spec_for(det, head=self.head), dets, self.head)
                self._log('info', f'standalone: enhancing the {det.class_name} at confidence '
                                  f'{det.confidence:.2f} -> {st.state.name}')

    def _remember_target(self) -> None:
        # Remembered as first seen from the home view, which is where it is seen again.
        spec, q = self.lea.spec, self.lea.query
        if spec is not None and spec.has_bearing:
            self.picker.remember(spec.bearing, spec.elevation, spec.feature)
        elif q is not None:
            self.picker.remember(q.bearing, q.elevation, q.feature)

    # ---- commands ------------------------------------------------------------------------
    def _send(self, cmd: HeadCommand, stamp: float, now: float, cmds: list[HeadCommand]) -> None:
        cmds.append(cmd)
        self.keepalive = None
        if cmd.mode == MODE_VELOCITY:
            self.wait = Wait('velocity', stamp + cmd.duration + self.cfg.settle_time)
            if cmd.moves and self.cfg.keepalive_period > 0:
                self.keepalive = (cmd, now, now)
        else:
            self.wait = Wait('absolute', stamp)

    def _stop(self, cmds: list[HeadCommand]) -> None:
        self.keepalive = None
        self.wait = None
        cmds.append(HeadCommand.stop())

    # ---- outputs -------------------------------------------------------------------------
    def status(self) -> Status:
        s = self.lea.status()
        if self.mode == MODE_STANDALONE:
            s = dataclasses.replace(s, message='[standalone] ' + s.message)
        return s

    def _log(self, level: str, text: str) -> None:
        self.events.append((level, text))

    def take_events(self) -> list[tuple[str, str]]:
        """The log lines since the last call, oldest first."""
        out, self.events = self.events, []
        return out
