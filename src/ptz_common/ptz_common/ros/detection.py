"""Detection / DetectionArray <-> ptz_common Detection."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from ptz_interfaces.msg import Detection as DetectionMsg, DetectionArray

from ..detection import Detection, DetectionError
from ..head import WORLD_EXTENT
from . import MessageError


def detection_from_msg(m: DetectionMsg, width: int, height: int) -> Detection:
    """A Detection of a ``width`` x ``height`` image. An all-zero bearing and elevation is the
    message's "no ray" and becomes NaN."""
    ray = bool(m.bearing or m.elevation)
    if ray and not (abs(m.bearing) <= 2 * math.pi and abs(m.elevation) <= math.pi / 2):
        raise MessageError(f'Detection ray must have |bearing| <= 2 pi and |elevation| <= pi/2 '
                           f'rad (both 0: no ray), got {m.bearing}, {m.elevation}')
    g = m.ground_position
    if m.has_ground_position and not all(abs(v) <= WORLD_EXTENT for v in (g.x, g.y, g.z)):
        raise MessageError(f'Detection.ground_position must be finite and within {WORLD_EXTENT:g} m '
                           f'of the origin, got ({g.x}, {g.y}, {g.z})')
    feature = np.asarray(m.feature, dtype=np.float32) if len(m.feature) else None
    if feature is not None and not np.all(np.isfinite(feature)):
        raise MessageError('Detection.feature has non-finite values')
    try:
        return Detection(
            class_name=m.class_name, confidence=float(m.confidence), cx=float(m.cx),
            cy=float(m.cy), width=float(m.width), height=float(m.height), image_width=int(width),
            image_height=int(height), truncated=bool(m.truncated), truth_id=int(m.truth_id),
            track_id=int(m.track_id), feature=feature,
            bearing=float(m.bearing) if ray else math.nan,
            elevation=float(m.elevation) if ray else math.nan,
            ground=(m.ground_position.x, m.ground_position.y, m.ground_position.z)
            if m.has_ground_position else None)
    except DetectionError as exc:
        raise MessageError(f'Detection: {exc}') from None


def detection_to_msg(d: Detection) -> DetectionMsg:
    m = DetectionMsg(track_id=int(d.track_id), truth_id=int(d.truth_id), class_name=d.class_name,
                     confidence=float(d.confidence), cx=float(d.cx), cy=float(d.cy),
                     width=float(d.width), height=float(d.height), truncated=bool(d.truncated),
                     x_offset=float(d.x_offset), y_offset=float(d.y_offset),
                     area_ratio=float(d.area_ratio))
    if d.has_ray:
        m.bearing, m.elevation = float(d.bearing), float(d.elevation)
    if d.ground is not None:
        m.has_ground_position = True
        m.ground_position = Point(x=float(d.ground[0]), y=float(d.ground[1]), z=float(d.ground[2]))
    if d.feature is not None:
        m.feature = np.asarray(d.feature, dtype=np.float32).tolist()
    return m


def detections_from_msg(msg: DetectionArray) -> list[Detection]:
    if msg.image_width == 0 or msg.image_height == 0:
        raise MessageError('DetectionArray.image_width/height must be > 0 '
                           f'(got {msg.image_width}x{msg.image_height})')
    return [detection_from_msg(d, msg.image_width, msg.image_height) for d in msg.detections]


def detections_to_msg(dets: list[Detection], camera_id: str, width: int, height: int,
                      header=None) -> DetectionArray:
    out = DetectionArray(camera_id=camera_id, image_width=int(width), image_height=int(height),
                         detections=[detection_to_msg(d) for d in dets])
    if header is not None:
        out.header = header
    return out
