"""Assignment / AssignmentArray <-> ptz_common Assignment / AssignmentSet.

The message has no "position known" flag yet: an all-zero bearing, elevation and
world_position means unknown, and becomes NaN / None here (and back)."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from ptz_interfaces.msg import Assignment as AssignmentMsg, AssignmentArray

from ..assignment import Assignment, AssignmentSet
from . import MessageError
from .ptz import sec_to_stamp, stamp_to_sec


def assignment_from_msg(a: AssignmentMsg) -> Assignment:
    p = a.world_position
    for name, v in (('bearing', a.bearing), ('elevation', a.elevation), ('world_position.x', p.x),
                    ('world_position.y', p.y), ('world_position.z', p.z)):
        if not math.isfinite(v):
            raise MessageError(f'Assignment.{name} is not finite ({v})')
    feature = np.asarray(a.feature, dtype=np.float32) if len(a.feature) else None
    if feature is not None and not np.all(np.isfinite(feature)):
        raise MessageError('Assignment.feature has non-finite values')
    known = any((a.bearing, a.elevation, p.x, p.y, p.z))
    return Assignment(camera_id=a.camera_id, target_id=int(a.global_target_id), feature=feature,
                      bearing=float(a.bearing) if known else math.nan,
                      elevation=float(a.elevation) if known else math.nan,
                      world_position=(float(p.x), float(p.y), float(p.z)) if (p.x or p.y or p.z) else None,
                      probabilities=tuple(float(v) for v in a.probabilities),
                      locked=bool(a.locked))


def assignment_to_msg(a: Assignment) -> AssignmentMsg:
    m = AssignmentMsg(camera_id=a.camera_id, global_target_id=int(a.target_id),
                      locked=bool(a.locked), probabilities=[float(v) for v in a.probabilities])
    if a.has_bearing:
        m.bearing, m.elevation = float(a.bearing), float(a.elevation)
    if a.world_position is not None:
        m.world_position = Point(x=float(a.world_position[0]), y=float(a.world_position[1]),
                                 z=float(a.world_position[2]))
    if a.feature is not None:
        m.feature = np.asarray(a.feature, dtype=np.float32).tolist()
    return m


def assignments_from_msg(msg: AssignmentArray) -> AssignmentSet:
    return AssignmentSet(decision_step=int(msg.decision_step),
                         target_ids=tuple(int(t) for t in msg.target_ids),
                         assignments=tuple(assignment_from_msg(a) for a in msg.assignments),
                         stamp=stamp_to_sec(msg.header.stamp))


def assignments_to_msg(s: AssignmentSet, frame_id: str = 'world') -> AssignmentArray:
    msg = AssignmentArray(decision_step=int(s.decision_step),
                          target_ids=[int(t) for t in s.target_ids],
                          assignments=[assignment_to_msg(a) for a in s.assignments])
    msg.header.stamp = sec_to_stamp(s.stamp)
    msg.header.frame_id = frame_id
    return msg
