"""Assignment / AssignmentArray <-> ptz_common Assignment / AssignmentSet.

The message says what is known with two flags: ``has_bearing`` (bearing and elevation valid)
and ``position_known`` (world_position, distance and world_velocity valid). Fields a flag marks invalid are
zero in the message and NaN / None here. A non-finite number anywhere is a bad message."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point, Vector3
from ptz_interfaces.msg import Assignment as AssignmentMsg, AssignmentArray

from ..assignment import Assignment, AssignmentSet
from ..head import WORLD_EXTENT
from . import MessageError
from .ptz import sec_to_stamp, stamp_to_sec

MAX_SPEED = 1e3   # m/s: no ground target tracked here moves faster; beyond it a track is corrupt


def assignment_from_msg(a: AssignmentMsg) -> Assignment:
    p = a.world_position
    for name, v in (('bearing', a.bearing), ('elevation', a.elevation), ('world_position.x', p.x),
                    ('world_position.y', p.y), ('world_position.z', p.z),
                    ('distance', a.distance), ('world_velocity.x', a.world_velocity.x),
                    ('world_velocity.y', a.world_velocity.y)):
        if not math.isfinite(v):
            raise MessageError(f'Assignment.{name} is not finite ({v})')
    if a.has_bearing and not (abs(a.bearing) <= 2 * math.pi and abs(a.elevation) <= math.pi / 2):
        raise MessageError(f'Assignment bearing and elevation must be within 2 pi and pi/2 rad, '
                           f'got {a.bearing}, {a.elevation}')
    if a.position_known:
        if not 0 <= a.distance <= 2 * WORLD_EXTENT:
            raise MessageError(f'Assignment.distance must be in [0, {2 * WORLD_EXTENT:g}] m when '
                               f'position_known, got {a.distance}')
        if not all(abs(v) <= WORLD_EXTENT for v in (p.x, p.y, p.z)):
            raise MessageError(f'Assignment.world_position must lie within {WORLD_EXTENT:g} m of the '
                               f'origin, got ({p.x}, {p.y}, {p.z})')
        if not math.hypot(a.world_velocity.x, a.world_velocity.y) <= MAX_SPEED:
            raise MessageError(f'Assignment.world_velocity must be at most {MAX_SPEED:g} m/s, got '
                               f'({a.world_velocity.x}, {a.world_velocity.y})')
    if not all(0.0 <= v <= 1.0 for v in a.probabilities):   # False for NaN too
        raise MessageError('Assignment.probabilities must be numbers in [0, 1]')
    feature = np.asarray(a.feature, dtype=np.float32) if len(a.feature) else None
    if feature is not None and not np.all(np.isfinite(feature)):
        raise MessageError('Assignment.feature has non-finite values')
    return Assignment(camera_id=a.camera_id, target_id=int(a.global_target_id), feature=feature,
                      bearing=float(a.bearing) if a.has_bearing else math.nan,
                      elevation=float(a.elevation) if a.has_bearing else math.nan,
                      world_position=(float(p.x), float(p.y), float(p.z)) if a.position_known else None,
                      probabilities=tuple(float(v) for v in a.probabilities),
                      locked=bool(a.locked),
                      class_name=a.class_name,
                      distance=float(a.distance) if a.position_known else math.nan,
                      velocity=((float(a.world_velocity.x), float(a.world_velocity.y))
                                if a.position_known else (0.0, 0.0)))


def assignment_to_msg(a: Assignment) -> AssignmentMsg:
    """The message of ``a``; a known world_position needs a finite distance (MessageError)."""
    m = AssignmentMsg(camera_id=a.camera_id, global_target_id=int(a.target_id),
                      class_name=a.class_name, locked=bool(a.locked),
                      probabilities=[float(v) for v in a.probabilities])
    if a.has_bearing:
        m.has_bearing = True
        m.bearing, m.elevation = float(a.bearing), float(a.elevation)
    if a.world_position is not None:
        if not (math.isfinite(a.distance) and a.distance >= 0):
            raise MessageError(f'Assignment of {a.camera_id}: a world_position needs its distance '
                               f'from the mount (finite, >= 0), got {a.distance}')
        m.position_known = True
        m.world_position = Point(x=float(a.world_position[0]), y=float(a.world_position[1]),
                                 z=float(a.world_position[2]))
        m.distance = float(a.distance)
        vx, vy = (float(v) for v in a.velocity)
        if not (math.isfinite(vx) and math.isfinite(vy)):
            raise MessageError(f'Assignment of {a.camera_id}: velocity is not finite ({vx}, {vy})')
        m.world_velocity = Vector3(x=vx, y=vy, z=0.0)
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
