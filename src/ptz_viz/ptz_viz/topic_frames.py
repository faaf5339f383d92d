"""Episode frames from the graph's topics, read from a bag or heard live. ROS-free.

Messages are duck-typed (rclpy's and rosbags' messages have the same fields) and matched by
header stamp, never by arrival order, as ``ptz_lab.stream_record`` does. A frame is one
``/sim/truth`` message (sim_node stamps every topic of a tick alike); for it each camera gets
- its head pose: the ``/<cam>/ptz/state`` of that stamp, else the latest before it;
- its boxes: the ``/<cam>/detections`` (what the LEA published to the planner) of exactly that
  stamp, else the ``/<cam>/sim/detections`` of that stamp (the simulator's detector, which the
  LEA's sim backend reads: the same boxes, for frames the LEA did not get to; a real-time LEA
  on a loaded machine processes one frame in two to four); none where neither exists (a box
  from another frame would sit on the wrong pixels);
- its LEA status, the planner's assignment and fused targets: the latest at or before it.
Global ids on boxes are matched by position (``frames.match_global_ids`` says why).
"""
from __future__ import annotations

import bisect
import re
from pathlib import Path

from ptz_lea_node.task import TaskState

from .frames import (NO_ID, Box, CameraFrame, Episode, EpisodeFrame, FusedTarget, TargetFrame,
                     with_global_ids)

TRUTH = '/sim/truth'
ASSIGNMENTS = '/gpa/assignments'
TARGETS = '/gpa/targets'
CAMERA_TOPICS = ('ptz/state', 'detections', 'sim/detections', 'lea/status')
_SUITE_NAME = re.compile(r'^(base|complex|scale)-s(\d+)-(\d+)$')
_SLACK = 1e-6


class EpisodeError(ValueError):
    """A recording that cannot give frames, with what it lacks."""


def stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def scenario_spec(name: str) -> str:
    """The ``catalog.resolve`` spec of a SimTruth.scenario name: suite scenarios are named
    ``<suite>-s<seed>-<index>`` (``suites.generate``), shipped ones by their own name."""
    m = _SUITE_NAME.match(name)
    return f'suite:{m[1]}:{int(m[2])}:{int(m[3])}' if m else name


def resolve_scenario(name: str, spec: str | None = None):
    """The scenario a recording names (or ``spec``, where given); EpisodeError when it cannot
    be found or is not the one recorded (the name must match)."""
    from ptz_sim_node.catalog import resolve
    from ptz_sim_node.scenario import ScenarioError
    try:
        scenario = resolve(spec or scenario_spec(name))
    except (ScenarioError, OSError) as exc:
        raise EpisodeError(f'scenario {name!r}: {exc}; pass the scenario spec explicitly') from None
    if name and scenario.name != name:
        raise EpisodeError(f'scenario {spec or scenario_spec(name)!r} is {scenario.name!r}, '
                           f'but the recording is of {name!r}')
    return scenario


# ---- one message each -----------------------------------------------------------------
def truth_targets(msg) -> tuple[TargetFrame, ...]:
    return tuple(TargetFrame(int(t.id), t.class_name, float(t.position.x), float(t.position.y),
                             float(t.heading), bool(t.enhanced)) for t in msg.targets)


def fused_targets(msg) -> tuple[FusedTarget, ...]:
    return tuple(FusedTarget(int(t.id), float(t.position.x), float(t.position.y),
                             bool(t.position_known), bool(t.enhanced)) for t in msg.targets)


def assigned_targets(msg) -> tuple[FusedTarget, ...]:
    """The fused targets an AssignmentArray names with a position: what a recording without
    /gpa/targets still says about them (their enhanced flags are not in it)."""
    if msg is None:
        return ()
    seen = {}
    for a in msg.assignments:
        if a.global_target_id != NO_ID and a.position_known:
            seen.setdefault(int(a.global_target_id), FusedTarget(
                int(a.global_target_id), float(a.world_position.x), float(a.world_position.y), True, False))
    return tuple(seen.values())


def boxes(msg) -> tuple[tuple[int, int], tuple[Box, ...]]:
    """(image size, boxes) of a DetectionArray."""
    out = tuple(Box(float(d.cx), float(d.cy), float(d.width), float(d.height), float(d.confidence),
                    d.class_name, int(d.track_id), int(d.truth_id),
                    (float(d.ground_position.x), float(d.ground_position.y)) if d.has_ground_position else None)
                for d in msg.detections)
    return (int(msg.image_width), int(msg.image_height)), out


def assignment_of(msg, camera_id: str):
    """(global target id, fused position or None) of a camera in an AssignmentArray."""
    for a in msg.assignments:
        if a.camera_id == camera_id:
            pos = (float(a.world_position.x), float(a.world_position.y)) if a.position_known else None
            return int(a.global_target_id), pos
    return NO_ID, None


def camera_frame(state, dets=None, status=None, assignments=None, source: str = 'lea') -> CameraFrame:
    """A CameraFrame from a PtzState and (each optional) the DetectionArray, LeaStatus and
    AssignmentArray that go with it; ``source``: who published the DetectionArray."""
    cid = state.camera_id
    size, bx = boxes(dets) if dets is not None else ((640, 360), None)
    gid, pos = assignment_of(assignments, cid) if assignments is not None else (NO_ID, None)
    lea_state, lea_conf = '', 0.0
    if status is not None:
        try:
            lea_state = TaskState(int(status.state)).name
        except ValueError:
            lea_state = f'state {int(status.state)}'
        lea_conf = float(status.confidence)
    m = state.mount_position
    return CameraFrame(camera_id=cid, pan=float(state.pan), tilt=float(state.tilt), zoom=float(state.zoom),
                       hfov=float(state.hfov), mount=(float(m.x), float(m.y), float(m.z)),
                       mount_yaw=float(state.mount_yaw),
                       rates=(float(state.pan_rate), float(state.tilt_rate), float(state.zoom_rate)),
                       image_size=size, boxes=bx, box_source=source if bx is not None else '', assigned_id=gid, assigned_position=pos,
                       lea_state=lea_state, lea_confidence=lea_conf)


# ---- a recording ----------------------------------------------------------------------
class _Series:
    """Messages of one topic by stamp: exact look-up and latest-at-or-before."""

    def __init__(self):
        self.stamps: list[float] = []
        self.msgs: list = []

    def add(self, t: float, msg) -> None:
        i = bisect.bisect_right(self.stamps, t)
        self.stamps.insert(i, t)
        self.msgs.insert(i, msg)

    def at_or_before(self, t: float):
        i = bisect.bisect_right(self.stamps, t + _SLACK) - 1
        return self.msgs[i] if i >= 0 else None

    def exactly(self, t: float):
        i = bisect.bisect_left(self.stamps, t - _SLACK)
        return self.msgs[i] if i < len(self.stamps) and abs(self.stamps[i] - t) <= _SLACK else None


class TopicFrames:
    """Collects the graph's messages (``add``, any order) and builds the frames."""

    def __init__(self):
        self.series: dict[str, _Series] = {}

    def add(self, topic: str, msg) -> None:
        self.series.setdefault(topic, _Series()).add(stamp(msg), msg)

    def _get(self, topic):
        return self.series.get(topic) or _Series()

    def frames(self) -> tuple[list[EpisodeFrame], str, list[str]]:
        """(frames in time order, the scenario name, notes on what was missing)."""
        truth = self._get(TRUTH)
        if not truth.msgs:
            raise EpisodeError(f'no {TRUTH} messages: camera views are re-drawn from simulator truth')
        cams = list(truth.msgs[-1].camera_ids)
        for c in cams:
            if not self._get(f'/{c}/ptz/state').msgs:
                raise EpisodeError(f'no /{c}/ptz/state messages: the head poses are needed to draw {c}')
        out, used = [], {'lea': 0, 'sim': 0, 'none': 0}
        for t, tm in zip(truth.stamps, truth.msgs):
            states = [self._get(f'/{c}/ptz/state').at_or_before(t) for c in cams]
            if any(s is None for s in states):
                continue   # before every head has reported: no pose to draw from
            assign = self._get(ASSIGNMENTS).at_or_before(t)
            cam_frames = []
            for c, st in zip(cams, states):
                dets, source = self._get(f'/{c}/detections').exactly(t), 'lea'
                if dets is None:
                    dets, source = self._get(f'/{c}/sim/detections').exactly(t), 'sim'
                used[source if dets is not None else 'none'] += 1
                cam_frames.append(camera_frame(st, dets, self._get(f'/{c}/lea/status').at_or_before(t), assign, source))
            fused = self._get(TARGETS).at_or_before(t)
            fused = fused_targets(fused) if fused is not None else assigned_targets(assign)
            frame = EpisodeFrame(time=float(tm.sim_time), cameras=tuple(cam_frames), targets=truth_targets(tm),
                                 fused=fused,
                                 decision_step=int(assign.decision_step) if assign is not None else 0)
            out.append(with_global_ids(frame))
        if not out:
            raise EpisodeError('no frame after every camera reported its head state')
        notes = []
        if used['sim'] or used['none']:
            notes.append(f"camera frames with the LEA's boxes: {used['lea']}, with the simulator's "
                         f"(the LEA skipped the frame): {used['sim']}, without boxes: {used['none']}")
        return out, truth.msgs[-1].scenario, notes


def wanted(topic: str) -> bool:
    return topic in (TRUTH, ASSIGNMENTS, TARGETS) or any(topic.endswith('/' + s) for s in CAMERA_TOPICS)


def from_bag(path, scenario: str | None = None) -> Episode:
    """The episode of a bag recorded from the graph (graph_eval's, make_replay_bag's).
    ``scenario``: a spec for ``catalog.resolve`` when the recorded name does not resolve."""
    from ptz_bag.bag_io import BagError, BagReader
    path = Path(path)
    tf = TopicFrames()
    try:
        with BagReader(path) as reader:
            topics = [t for t in reader.topics if wanted(t)]
            if TRUTH not in topics:
                raise EpisodeError(f'{path}: no {TRUTH} topic (has {sorted(reader.topics)}); '
                                   'camera views are re-drawn from simulator truth')
            for m in reader.messages(topics, deserialize=True):
                tf.add(m.topic, m.data)
    except BagError as exc:
        raise EpisodeError(f'{path}: {exc}') from None
    try:
        frames, name, notes = tf.frames()
    except EpisodeError as exc:
        raise EpisodeError(f'{path}: {exc}') from None
    sc = resolve_scenario(name, scenario)
    if TARGETS not in topics:
        notes.append(f'no {TARGETS}: fused targets taken from the assignments')
    where = '/'.join(path.resolve().parts[-2:])
    return Episode(frames=frames, scenario=sc, source=f'bag {where}', notes=notes)



class LatestFrame:
    """A live view: the newest message of each topic and the frame they make now. No stamp
    matching (a live picture shows the latest of everything); cameras without a head state yet
    are left out."""

    def __init__(self, camera_ids):
        self.camera_ids = list(camera_ids)
        self.latest: dict = {}

    def add(self, topic: str, msg) -> None:
        self.latest[topic] = msg

    def frame(self, now: float) -> EpisodeFrame | None:
        get = self.latest.get
        assign = get(ASSIGNMENTS)
        cams = tuple(camera_frame(get(f'/{c}/ptz/state'), get(f'/{c}/detections'), get(f'/{c}/lea/status'), assign)
                     for c in self.camera_ids if get(f'/{c}/ptz/state') is not None)
        if not cams:
            return None
        truth, fused = get(TRUTH), get(TARGETS)
        frame = EpisodeFrame(time=float(truth.sim_time) if truth is not None else now, cameras=cams,
                             targets=truth_targets(truth) if truth is not None else (),
                             fused=fused_targets(fused) if fused is not None else assigned_targets(assign),
                             decision_step=int(assign.decision_step) if assign is not None else 0)
        return with_global_ids(frame)
