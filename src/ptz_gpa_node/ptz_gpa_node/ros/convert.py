"""gpa_node's converters: LeaStatus <-> LeaReport, GlobalTarget(Array) <-> the planner's
GlobalTarget, and a DetectionArray as the planner may see it (truth ids cleared, bad detections
set apart). Bad messages raise ``ptz_common.ros.MessageError`` naming the field."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point, Vector3
from ptz_common.assignment import AssignmentSet
from ptz_common.detection import NO_ID, Detection
from ptz_common.ros import MessageError
from ptz_common.ros.detection import detection_from_msg
from ptz_common.ros.ptz import sec_to_stamp, stamp_to_sec
from ptz_interfaces.msg import DetectionArray, GlobalTarget as GlobalTargetMsg, GlobalTargetArray, LeaStatus

from ..observation import LEA_FAILED, GlobalTarget, LeaReport, Sighting


def lea_report_from_msg(m: LeaStatus) -> LeaReport:
    if m.state > LEA_FAILED:
        raise MessageError(f'LeaStatus.state {m.state} is not one of the STATE_* values (0..{LEA_FAILED})')
    for name in ('confidence', 'best_confidence'):
        v = getattr(m, name)
        if not (math.isfinite(v) and 0.0 <= v <= 1.0):
            raise MessageError(f'LeaStatus.{name} must be a finite number in [0, 1], got {v}')
    return LeaReport(state=int(m.state), target_id=int(m.global_target_id),
                     decision_step=int(m.decision_step), confidence=float(m.confidence),
                     best_confidence=float(m.best_confidence), steps=int(m.steps),
                     stamp=stamp_to_sec(m.header.stamp))


def lea_report_to_msg(r: LeaReport, camera_id: str) -> LeaStatus:
    m = LeaStatus(camera_id=camera_id, state=int(r.state), global_target_id=int(r.target_id),
                  decision_step=int(r.decision_step), confidence=float(r.confidence),
                  best_confidence=float(r.best_confidence), steps=int(r.steps))
    m.header.stamp = sec_to_stamp(r.stamp)
    return m


def planner_detections_from_msg(msg: DetectionArray) -> tuple[list[Detection], list[str]]:
    """The detections that convert (``truth_id`` cleared: the planner never reads it) and the
    error text of each one that does not (a NaN box or confidence, a non-finite feature)."""
    good, errors = [], []
    for k, d in enumerate(msg.detections):
        try:
            det = detection_from_msg(d, msg.image_width, msg.image_height)
        except MessageError as exc:
            errors.append(f'detection {k}: {exc}')
            continue
        good.append(det if det.truth_id == NO_ID else det.with_(truth_id=NO_ID))
    return good, errors


def global_target_to_msg(t: GlobalTarget, assigned: tuple[str, ...] = ()) -> GlobalTargetMsg:
    """``assigned``: the cameras whose task in this decision is ``t``."""
    m = GlobalTargetMsg(id=int(t.id), class_name=t.class_name, position_known=bool(t.position_known),
                        observing_cameras=[s.camera_id for s in t.sightings],
                        camera_confidences=[float(s.confidence) for s in t.sightings],
                        assigned_cameras=list(assigned),
                        initial_confidence=float(t.initial_confidence),
                        best_confidence=float(t.best_confidence), enhanced=bool(t.enhanced),
                        last_seen=sec_to_stamp(t.last_seen))
    if t.position_known:
        m.position = Point(x=float(t.position[0]), y=float(t.position[1]), z=0.0)
        m.velocity = Vector3(x=float(t.velocity[0]), y=float(t.velocity[1]), z=0.0)
    if t.feature is not None:
        m.feature = np.asarray(t.feature, dtype=np.float32).tolist()
    return m


def global_target_from_msg(m: GlobalTargetMsg) -> tuple[GlobalTarget, tuple[str, ...]]:
    """The target and its assigned cameras. Sightings carry camera and confidence only (the
    message has no per-camera ray): bearing and elevation are NaN."""
    if len(m.observing_cameras) != len(m.camera_confidences):
        raise MessageError(f'GlobalTarget {m.id}: {len(m.observing_cameras)} observing_cameras but '
                           f'{len(m.camera_confidences)} camera_confidences (must be parallel)')
    for name, v in (('position.x', m.position.x), ('position.y', m.position.y),
                    ('velocity.x', m.velocity.x), ('velocity.y', m.velocity.y),
                    ('initial_confidence', m.initial_confidence),
                    ('best_confidence', m.best_confidence), *(
                        (f'camera_confidences[{k}]', c) for k, c in enumerate(m.camera_confidences))):
        if not math.isfinite(v):
            raise MessageError(f'GlobalTarget {m.id}: {name} is not finite ({v})')
    feature = np.asarray(m.feature, dtype=np.float32) if len(m.feature) else None
    if feature is not None and not np.all(np.isfinite(feature)):
        raise MessageError(f'GlobalTarget {m.id}: feature has non-finite values')
    known = bool(m.position_known)
    t = GlobalTarget(id=int(m.id), class_name=m.class_name, position_known=known,
                     position=(float(m.position.x), float(m.position.y)) if known else (0.0, 0.0),
                     velocity=(float(m.velocity.x), float(m.velocity.y)) if known else (0.0, 0.0),
                     feature=feature,
                     sightings=tuple(Sighting(camera_id=c, confidence=float(v), bearing=math.nan,
                                              elevation=math.nan)
                                     for c, v in zip(m.observing_cameras, m.camera_confidences)),
                     initial_confidence=float(m.initial_confidence),
                     best_confidence=float(m.best_confidence), enhanced=bool(m.enhanced),
                     last_seen=stamp_to_sec(m.last_seen))
    return t, tuple(m.assigned_cameras)


def assigned_cameras(assignments: AssignmentSet | None) -> dict[int, tuple[str, ...]]:
    """Target id -> the cameras whose row of ``assignments`` names it."""
    out: dict[int, list[str]] = {}
    for a in (assignments.assignments if assignments is not None else ()):
        if not a.idle:
            out.setdefault(int(a.target_id), []).append(a.camera_id)
    return {k: tuple(v) for k, v in out.items()}


def global_targets_to_msg(targets, assignments: AssignmentSet | None, stamp: float,
                          frame_id: str = 'world') -> GlobalTargetArray:
    by_target = assigned_cameras(assignments)
    msg = GlobalTargetArray(targets=[global_target_to_msg(t, by_target.get(int(t.id), ()))
                                     for t in targets])
    msg.header.stamp = sec_to_stamp(stamp)
    msg.header.frame_id = frame_id
    return msg


def global_targets_from_msg(msg: GlobalTargetArray) -> tuple[list[GlobalTarget], dict[int, tuple[str, ...]], float]:
    """(targets, target id -> assigned cameras, stamp)."""
    pairs = [global_target_from_msg(m) for m in msg.targets]
    return [t for t, _ in pairs], {t.id: a for t, a in pairs if a}, stamp_to_sec(msg.header.stamp)
