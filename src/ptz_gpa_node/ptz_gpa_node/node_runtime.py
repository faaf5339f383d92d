"""gpa_node's rules, ROS-free: the latest inputs per camera, bad-input accounting, staleness,
when to decide (paper figure 4) and when to re-send the standing decision.

gpa_node converts messages and hands them here with its clock's ``now`` (the time base of the
message stamps); ``tick(now)`` says what to publish. Tests drive this class directly.

**Inputs.** Per configured camera the latest PtzState (``HeadState``), DetectionArray and
LeaStatus (``LeaReport``). A message is refused, counted by kind and kept out of the planner:

- ``unknown_camera``: its camera_id is not the camera whose topic it came on (or not configured);
- ``invalid_value``: a NaN or out-of-range field (a detection's box, confidence, ray, ground
  point, feature; a head state that cannot be aimed with; an LEA state that does not exist);
- ``feature_length``: a detection feature whose length is not ``feature_dim`` (or, with
  feature_dim 0, the length of the first feature heard);
- ``stamp``: a stamp older than the last accepted one of that camera and topic, further than
  ``stamp_tolerance`` ahead of the clock, or older than ``stale_timeout``;
- ``tracker_input``: a planner input the tracker refused (``TrackerInputError``; the checks above
  make this unlikely); the decision is skipped and every camera's detections are dropped.

A bad detection is dropped from its frame, the rest of the frame is used; the other kinds refuse
the whole message. A detection message's ``truth_id`` never reaches the planner (the converter
clears it).

**Stale cameras.** A camera is *live* while each of its three topics was heard (with an accepted
message) within ``stale_timeout`` and its driver reports the head OK: a head whose PtzState says
STALE (no fresh position reading) or FAULT (link down) cannot be aimed, so it is left out at the
next check and taken back with its first OK state. Decisions cover the live cameras only; a stale camera gets no
Assignment row, which its LEA (if it still runs) takes as "no task".

**Hand-over.** A decision made because cameras dropped out gives each task they had (a target
no live camera is on) to a spare camera: one the planner left idle, else one doubling up on a
target with another camera, whose lock it lifts. With no spare, the target waits until a camera
finishes (busy LEAs keep their tasks, paper figure 4).

**When to decide** (first match, never sooner than ``min_decision_interval`` after the last):

1. no decision yet: once every camera is live, or ``stale_timeout`` after the first accepted
   message with the cameras live then; after ``clear_targets`` (gpa_node's ``~/clear_targets``
   service), once every live camera sent a frame stamped after it, or ``stale_timeout`` later;
2. the set of live cameras changed, or a camera of the standing decision dropped out and is back
   (also when every camera was gone and no decision could be made meanwhile);
3. some cameras have tasks (*work*): once ``decide_on_finished`` of them (at most all of them)
   *finished*: their LEA reported DONE, LOST or FAILED on the task, or IDLE after having taken
   it (paper figure 4; the LEAs still busy keep their tasks, locked). A camera sent back to
   the target its LEA reports DONE on does not work: the LEA holds that task instead of
   confirming it again (``ptz_lea_node.runtime``), so it can never finish it;
4. no camera works: every ``idle_decision_period``;
5. ``max_decision_period`` since the last decision.

An LEA *takes* a task once its LeaStatus names the task's target with the decision step the task
came from (for a locked repeat: the step of the task it keeps), so the status it sent before it
heard the decision does not count as finishing the new task.

**Re-sending.** Between decisions the standing AssignmentArray is re-sent every
``republish_period`` (same decision step, so LEAs keep their tasks), well inside the LEAs'
standalone timeout (5 s).
"""
from __future__ import annotations

import collections
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from ptz_common.assignment import AssignmentSet
from ptz_common.detection import NO_ID, Detection
from ptz_common.head import STATUS_FAULT, STATUS_OK, HeadState

from .assignments import make_assignments
from .input_check import TrackerInputError, check_input
from .node_config import GpaNodeConfig
from .observation import LEA_DONE, LEA_FAILED, LEA_IDLE, LEA_LOST, CameraObservation, LeaReport, PlannerInput
from .planner import Decision, GpaPlanner

BAD_KINDS = ('unknown_camera', 'invalid_value', 'feature_length', 'stamp', 'tracker_input')
TERMINAL = frozenset({LEA_DONE, LEA_LOST, LEA_FAILED})
_NEVER = -math.inf


@dataclass
class CameraInputs:
    """The latest accepted messages of one camera; ``*_recv`` are clock times of arrival."""
    camera_id: str
    head: HeadState | None = None
    head_stamp: float = _NEVER
    head_recv: float = _NEVER
    detections: tuple[Detection, ...] = ()
    det_stamp: float = _NEVER
    det_recv: float = _NEVER
    lea: LeaReport | None = None
    lea_stamp: float = _NEVER
    lea_recv: float = _NEVER

    def live(self, now: float, timeout: float) -> bool:
        return (min(self.head_recv, self.det_recv, self.lea_recv) >= now - timeout
                and self.head.status == STATUS_OK)

    def missing(self, now: float, timeout: float) -> list[str]:
        """Why the camera is not live: the topics not heard within ``timeout``, and a head
        whose driver reports STALE or FAULT."""
        out = [topic for topic, t in (('ptz/state', self.head_recv), ('detections', self.det_recv),
                                      ('lea/status', self.lea_recv)) if t < now - timeout]
        if self.head is not None and self.head.status != STATUS_OK:
            word = 'FAULT' if self.head.status == STATUS_FAULT else 'STALE'
            why = f': {self.head.status_message}' if self.head.status_message else ''
            out.append(f'head {word}{why}')
        return out


@dataclass
class Task:
    """A working camera's task in the standing decision."""
    target_id: int
    step: int                 # decision step the LEA reports while on it
    taken: bool = False


@dataclass
class Output:
    """What gpa_node publishes after a tick."""
    decision: Decision | None = None          # a new decision: assignments and targets
    republish: AssignmentSet | None = None    # the standing one again
    reason: str = ''


@dataclass
class BadInputs:
    counts: collections.Counter = field(default_factory=collections.Counter)
    last: dict = field(default_factory=dict)      # kind -> (text, clock time)
    logged: dict = field(default_factory=dict)    # kind -> clock time last logged

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def latest(self) -> tuple[str, str, float] | None:
        if not self.last:
            return None
        kind = max(self.last, key=lambda k: self.last[k][1])
        return kind, *self.last[kind]


class GpaRuntime:
    def __init__(self, cfg: GpaNodeConfig, planner: GpaPlanner, now: float):
        self.cfg = cfg
        self.planner = planner
        self.started = now
        self.first_heard: float | None = None     # clock time of the first accepted message
        self.cameras = {cid: CameraInputs(cid) for cid in cfg.camera_ids}
        self.feature_dim: int | None = cfg.feature_dim or None
        self.bad = BadInputs()
        self.events: list[tuple[str, str]] = []
        self.step = 0
        self.standing: Decision | None = None
        self.standing_cameras: tuple[str, ...] = ()
        self.dropped: set[str] = set()            # standing cameras not live at some check since
        self.tasks: dict[str, Task] = {}
        self.decided_at = _NEVER
        self.published_at = _NEVER
        self.last_reason = ''
        self.last_stamp: float | None = None
        self.decision_seconds = 0.0               # wall time the last decision took (node sets it)
        self.cleared_at: float | None = None      # clock time of a clear_targets not decided on yet

    # ---- bad inputs --------------------------------------------------------------------------
    def reject(self, kind: str, text: str, now: float) -> None:
        """Count one bad input; the first of a kind, and then one per warn_hold, is logged."""
        if kind not in BAD_KINDS:
            raise ValueError(f'unknown bad-input kind {kind!r}')
        b = self.bad
        b.counts[kind] += 1
        b.last[kind] = (text, now)
        if now - b.logged.get(kind, _NEVER) >= self.cfg.warn_hold:
            b.logged[kind] = now
            self.events.append(('warn', f'bad input ({kind}, {b.counts[kind]} so far): {text}'))

    def warning(self, now: float) -> bool:
        """Some bad input within warn_hold."""
        latest = self.bad.latest()
        return latest is not None and now - latest[2] <= self.cfg.warn_hold

    def take_events(self) -> list[tuple[str, str]]:
        out, self.events = self.events, []
        return out

    def _camera(self, topic_camera: str, msg_camera: str, what: str, now: float) -> CameraInputs | None:
        cam = self.cameras.get(topic_camera)
        if cam is None or msg_camera != topic_camera:
            self.reject('unknown_camera', f'{what} on /{topic_camera} says camera_id '
                                          f'{msg_camera!r}; this planner plans '
                                          f'{list(self.cameras)}', now)
            return None
        return cam

    def _stamp_ok(self, cam: CameraInputs, what: str, stamp: float, last: float, now: float) -> bool:
        cfg = self.cfg
        if not math.isfinite(stamp):
            problem = f'is not finite ({stamp})'
        elif stamp < last:
            problem = f'{stamp:.3f} is older than the last one, {last:.3f} (out of order)'
        elif stamp > now + cfg.stamp_tolerance:
            problem = f'{stamp:.3f} is {stamp - now:.3f} s ahead of this node\'s clock'
        elif stamp < now - cfg.stale_timeout:
            problem = f'{stamp:.3f} is {now - stamp:.3f} s old (stale_timeout {cfg.stale_timeout} s)'
        else:
            return True
        self.reject('stamp', f'{cam.camera_id} {what} stamp {problem}', now)
        return False

    # ---- inputs ------------------------------------------------------------------------------
    def on_state(self, topic_camera: str, head: HeadState, now: float) -> bool:
        cam = self._camera(topic_camera, head.camera_id, 'PtzState', now)
        if cam is None:
            return False
        try:
            head.validate()
        except ValueError as exc:
            self.reject('invalid_value', f'{topic_camera} PtzState: {exc}', now)
            return False
        if not self._stamp_ok(cam, 'PtzState', head.stamp, cam.head_stamp, now):
            return False
        cam.head, cam.head_stamp, cam.head_recv = head, head.stamp, now
        self._heard(now)
        return True

    def on_lea(self, topic_camera: str, camera_id: str, report: LeaReport, now: float) -> bool:
        cam = self._camera(topic_camera, camera_id, 'LeaStatus', now)
        if cam is None or not self._stamp_ok(cam, 'LeaStatus', report.stamp, cam.lea_stamp, now):
            return False
        cam.lea, cam.lea_stamp, cam.lea_recv = report, report.stamp, now
        self._heard(now)
        task = self.tasks.get(topic_camera)
        if task is not None and report.target_id == task.target_id and report.decision_step >= task.step:
            task.taken = True
        return True

    def on_detections(self, topic_camera: str, camera_id: str, stamp: float,
                      detections: list[Detection], errors: list[str], now: float) -> bool:
        """One DetectionArray: ``detections`` converted, ``errors`` the texts of those that
        could not be (each counted as invalid_value)."""
        cam = self._camera(topic_camera, camera_id, 'DetectionArray', now)
        if cam is None:
            return False
        if stamp == cam.det_stamp:
            return False          # the same frame again (a duplicate, not an error)
        if not self._stamp_ok(cam, 'DetectionArray', stamp, cam.det_stamp, now):
            return False
        for text in errors:
            self.reject('invalid_value', f'{topic_camera} detection: {text}', now)
        good = []
        for k, det in enumerate(detections):
            det = det if det.truth_id == NO_ID else _without_truth(det)
            where = f'{topic_camera} detection {k}'
            length = None if det.feature is None else int(np.asarray(det.feature).size)
            if length is not None and self.feature_dim is not None and length != self.feature_dim:
                self.reject('feature_length', f'{where}: feature length {length}, expected '
                                              f'{self.feature_dim}', now)
                continue
            probe = PlannerInput(stamp=stamp, cameras=(CameraObservation(
                camera_id=topic_camera, head=HeadState(), detections=(det,),
                detections_stamp=stamp),))
            try:
                dim = check_input(probe, None, {}, self.feature_dim)
            except TrackerInputError as exc:
                self.reject('invalid_value', f'{where}: {str(exc).split(": ", 1)[-1]}', now)
                continue
            self.feature_dim = dim if dim is not None else self.feature_dim
            good.append(det)
        cam.detections, cam.det_stamp, cam.det_recv = tuple(good), stamp, now
        self._heard(now)
        return True

    def _heard(self, now: float) -> None:
        if self.first_heard is None:
            self.first_heard = now

    # ---- decisions ---------------------------------------------------------------------------
    def live(self, now: float) -> list[str]:
        return [cid for cid, c in self.cameras.items() if c.live(now, self.cfg.stale_timeout)]

    def finished(self) -> list[str]:
        out = []
        for cid, task in self.tasks.items():
            lea = self.cameras[cid].lea
            if lea is None or not task.taken:
                continue
            if (lea.state in TERMINAL and lea.target_id == task.target_id
                    and lea.decision_step >= task.step) or lea.state == LEA_IDLE:
                out.append(cid)
        return out

    def due(self, now: float) -> str | None:
        """Why a decision is due now, or None (module docstring)."""
        cfg = self.cfg
        live = self.live(now)
        # A camera of the standing decision that dropped out and is back counts as changed even
        # when no decision could be made meanwhile (every camera stale: the simulator or the
        # network was gone): the world went on without the plan.
        self.dropped |= set(self.standing_cameras) - set(live)
        if not live:
            return None
        if self.standing is None:
            if len(live) == len(self.cameras):
                return 'first decision'
            if now - self.first_heard >= cfg.stale_timeout:
                return f'first decision, without {sorted(set(self.cameras) - set(live))}'
            return None
        if self.cleared_at is not None:
            fresh = all(self.cameras[c].det_stamp > self.cleared_at for c in live)
            return 'targets cleared' if fresh or now - self.cleared_at >= cfg.stale_timeout else None
        since = now - self.decided_at
        if since < cfg.min_decision_interval:
            return None
        if tuple(live) != self.standing_cameras or self.dropped & set(live):
            gone = sorted(set(self.standing_cameras) - set(live))
            new = sorted((set(live) - set(self.standing_cameras)) | (self.dropped & set(live)))
            return 'cameras changed:' + (f' stale {gone}' if gone else '') + (f' back {new}' if new else '')
        if self.tasks:
            done = self.finished()
            if len(done) >= min(cfg.decide_on_finished, len(self.tasks)):
                return f'{", ".join(done)} finished'
        elif since >= cfg.idle_decision_period:
            return 'no camera has a task'
        if since >= cfg.max_decision_period:
            return f'max_decision_period ({cfg.max_decision_period} s)'
        return None

    def clear_targets(self, now: float) -> int:
        """The scene changed wholesale (the simulator was reset, an operator starts over): the
        planner forgets every target (ids count on) and the tasks on them, the frames heard so
        far are dropped, and a decision is due once every live camera has sent a frame stamped
        after ``now`` (or ``stale_timeout`` later). How many targets were forgotten."""
        for c in self.cameras.values():
            c.detections = ()
        self.tasks = {}
        self.cleared_at = now
        return self.planner.forget_targets()

    def planner_input(self, now: float) -> PlannerInput:
        cams = []
        stamps = [now] + ([self.last_stamp] if self.last_stamp is not None else [])
        for cid in self.live(now):
            c = self.cameras[cid]
            stamps.append(c.det_stamp)
            cams.append(CameraObservation(camera_id=cid, head=c.head, detections=c.detections,
                                          detections_stamp=c.det_stamp, lea=c.lea))
        return PlannerInput(stamp=max(stamps), cameras=tuple(cams))

    def decide(self, now: float, reason: str) -> Decision | None:
        inp = self.planner_input(now)
        try:
            graph = self.planner.observe(inp)
        except TrackerInputError as exc:
            self.reject('tracker_input', str(exc), now)
            for c in self.cameras.values():
                c.detections = ()
            return None
        decision = self.planner.decide(graph, self.step + 1)
        decision = self._hand_over(inp, decision)
        self.step += 1
        self.last_stamp = inp.stamp
        self.standing = decision
        self.standing_cameras = inp.camera_ids
        self.dropped = set()
        self.decided_at = now
        self.cleared_at = None
        self.last_reason = reason
        leas = {c.camera_id: c.lea for c in inp.cameras}
        self.tasks = {}
        for a in decision.assignments.assignments:
            lea = leas[a.camera_id]
            if a.idle or (not a.locked and lea.state == LEA_DONE and lea.target_id == a.target_id):
                continue   # idle, or a hold: the LEA keeps the target it confirmed (no work)
            step = lea.decision_step if a.locked else decision.assignments.decision_step
            task = Task(target_id=int(a.target_id), step=int(step))
            task.taken = lea.target_id == task.target_id and lea.decision_step >= task.step
            self.tasks[a.camera_id] = task
        return decision

    def _hand_over(self, inp: PlannerInput, decision: Decision) -> Decision:
        """The tasks of cameras that dropped out, to spare cameras (module docstring)."""
        live = set(inp.camera_ids)
        orphans = [t.target_id for cid, t in self.tasks.items() if cid not in live]
        rows = {a.camera_id: a for a in decision.assignments.assignments}
        known = {t.id for t in decision.targets}
        choice = {cid: a.target_id for cid, a in rows.items() if not a.idle}
        freed = set()
        for orphan in orphans:
            if orphan in choice.values() or orphan not in known:
                continue
            on = collections.Counter(choice.values())
            spares = [cid for cid in rows if cid not in choice] + \
                     [cid for cid in rows if cid in choice and on[choice[cid]] > 1]
            if not spares:
                continue
            choice[spares[0]] = orphan
            freed.add(spares[0])
            self.events.append(('info', f'{spares[0]} takes target {orphan} over from a camera '
                                        'that dropped out'))
        if not freed:
            return decision
        # A freed camera's LEA is no longer locked on what it was doing: it is sent the orphan.
        cams = tuple(dataclasses.replace(c, lea=dataclasses.replace(c.lea, state=LEA_IDLE))
                     if c.camera_id in freed else c for c in inp.cameras)
        probs = {cid: a.probabilities for cid, a in rows.items() if a.probabilities}
        sets = make_assignments(dataclasses.replace(inp, cameras=cams), decision.targets, choice,
                                decision.assignments.decision_step, probabilities=probs or None)
        return dataclasses.replace(decision, assignments=sets)

    def tick(self, now: float) -> Output:
        reason = self.due(now)
        if reason is not None:
            decision = self.decide(now, reason)
            if decision is not None:
                self.published_at = now
                return Output(decision=decision, reason=reason)
        if self.standing is not None and now - self.published_at >= self.cfg.republish_period:
            self.published_at = now
            return Output(republish=self.standing.assignments, reason='republish')
        return Output()


def _without_truth(det: Detection) -> Detection:
    """The planner never reads truth_id; it does not even receive it."""
    return det.with_(truth_id=NO_ID)
