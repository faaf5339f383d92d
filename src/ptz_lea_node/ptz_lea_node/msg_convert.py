"""Conversions between ptz_interfaces / sensor_msgs messages and the LEA core's plain objects.

Symmetric pairs (``*_from_msg`` / ``*_to_msg``) so a round trip is the identity on the fields
the core uses. Imports message types only, never rclpy: the node stays the only ROS-aware file.
Bad messages raise ``MessageError`` naming the field.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from ptz_interfaces.msg import Assignment, Detection as DetectionMsg, DetectionArray, LeaStatus
from ptz_interfaces.msg import PtzCommand, PtzState
from sensor_msgs.msg import Image

from .detection import Detection, DetectorError
from .executor import HeadRequest, Status
from .task import TaskSpec
from .view_geometry import HeadView


class MessageError(ValueError):
    pass


# ---- PtzState <-> HeadView ---------------------------------------------------------------

def head_from_msg(msg: PtzState) -> HeadView:
    for name in ('pan', 'tilt', 'zoom', 'hfov', 'vfov', 'mount_yaw'):
        v = getattr(msg, name)
        if not math.isfinite(v):
            raise MessageError(f'PtzState.{name} is not finite ({v})')
    if not (0 < msg.hfov < math.pi and 0 < msg.vfov < math.pi):
        raise MessageError(f'PtzState fov out of (0, pi): hfov {msg.hfov}, vfov {msg.vfov}')
    if not msg.zoom > 0:
        raise MessageError(f'PtzState.zoom must be > 0, got {msg.zoom}')
    zoom_lo = msg.zoom_min if msg.zoom_min > 0 else msg.zoom
    zoom_hi = msg.zoom_max if msg.zoom_max >= zoom_lo else zoom_lo
    p = msg.mount_position
    return HeadView(pan=msg.pan, tilt=msg.tilt, zoom=msg.zoom, hfov=msg.hfov, vfov=msg.vfov,
                    mount_yaw=msg.mount_yaw, mount_position=(p.x, p.y, p.z),
                    pan_limits=(msg.pan_min, msg.pan_max), tilt_limits=(msg.tilt_min, msg.tilt_max),
                    zoom_limits=(zoom_lo, zoom_hi), max_pan_rate=msg.max_pan_rate,
                    max_tilt_rate=msg.max_tilt_rate, moving=msg.moving)


def head_to_msg(h: HeadView, camera_id: str = '') -> PtzState:
    m = PtzState(camera_id=camera_id, pan=h.pan, tilt=h.tilt, zoom=h.zoom, hfov=h.hfov,
                 vfov=h.vfov, moving=h.moving, pan_min=h.pan_limits[0], pan_max=h.pan_limits[1],
                 tilt_min=h.tilt_limits[0], tilt_max=h.tilt_limits[1], zoom_min=h.zoom_limits[0],
                 zoom_max=h.zoom_limits[1], max_pan_rate=h.max_pan_rate,
                 max_tilt_rate=h.max_tilt_rate, mount_yaw=h.mount_yaw)
    m.mount_position = Point(x=float(h.mount_position[0]), y=float(h.mount_position[1]),
                             z=float(h.mount_position[2]))
    return m


# ---- Detection <-> DetectionMsg ----------------------------------------------------------

def detection_from_msg(m: DetectionMsg, width: int, height: int) -> Detection:
    try:
        return Detection(
            class_name=m.class_name, confidence=float(m.confidence), cx=float(m.cx),
            cy=float(m.cy), width=float(m.width), height=float(m.height), image_width=int(width),
            image_height=int(height), truncated=bool(m.truncated), truth_id=int(m.truth_id),
            track_id=int(m.track_id),
            feature=np.asarray(m.feature, dtype=np.float32) if len(m.feature) else None,
            bearing=float(m.bearing) if m.bearing or m.elevation else math.nan,
            elevation=float(m.elevation) if m.bearing or m.elevation else math.nan,
            ground=(m.ground_position.x, m.ground_position.y, m.ground_position.z)
            if m.has_ground_position else None)
    except DetectorError as exc:
        raise MessageError(f'Detection: {exc}') from None


def detection_to_msg(d: Detection) -> DetectionMsg:
    m = DetectionMsg(track_id=int(d.track_id), truth_id=int(d.truth_id), class_name=d.class_name,
                     confidence=float(d.confidence), cx=float(d.cx), cy=float(d.cy),
                     width=float(d.width), height=float(d.height), truncated=bool(d.truncated),
                     x_offset=float(d.x_offset), y_offset=float(d.y_offset),
                     area_ratio=float(d.area_ratio))
    if math.isfinite(d.bearing) and math.isfinite(d.elevation):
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


# ---- Assignment -> TaskSpec ----------------------------------------------------------------

def spec_from_assignment(a: Assignment, decision_step: int, head: HeadView | None) -> TaskSpec | None:
    """The task of one Assignment row, or None for NO_TARGET. An all-zero bearing, elevation and
    world position means the GPA did not know where the target is."""
    if a.global_target_id == Assignment.NO_TARGET:
        return None
    p = a.world_position
    for name, v in (('bearing', a.bearing), ('elevation', a.elevation), ('world_position.x', p.x),
                    ('world_position.y', p.y), ('world_position.z', p.z)):
        if not math.isfinite(v):
            raise MessageError(f'Assignment.{name} is not finite ({v})')
    known = any((a.bearing, a.elevation, p.x, p.y, p.z))
    distance = math.nan
    if known and head is not None and (p.x or p.y):
        distance = math.hypot(p.x - head.mount_position[0], p.y - head.mount_position[1])
    feature = np.asarray(a.feature, dtype=np.float32) if len(a.feature) else None
    if feature is not None and not np.all(np.isfinite(feature)):
        raise MessageError('Assignment.feature has non-finite values')
    return TaskSpec(target_id=int(a.global_target_id), decision_step=int(decision_step),
                    feature=feature, bearing=a.bearing if known else math.nan,
                    elevation=a.elevation if known else math.nan, distance=distance,
                    locked=bool(a.locked))


def assignment_from_spec(spec: TaskSpec, camera_id: str) -> Assignment:
    """Inverse of spec_from_assignment (tests, tools); world_position is left at 0."""
    a = Assignment(camera_id=camera_id, global_target_id=int(spec.target_id),
                   locked=bool(spec.locked))
    if spec.has_bearing:
        a.bearing, a.elevation = float(spec.bearing), float(spec.elevation)
    if spec.feature is not None:
        a.feature = np.asarray(spec.feature, dtype=np.float32).tolist()
    return a


# ---- HeadRequest -> PtzCommand, Status -> LeaStatus ----------------------------------------

def request_to_msg(r: HeadRequest) -> PtzCommand:
    return PtzCommand(mode=int(r.mode), pan=float(r.pan), tilt=float(r.tilt), zoom=float(r.zoom),
                      pan_rate=float(r.pan_rate), tilt_rate=float(r.tilt_rate),
                      zoom_rate=float(r.zoom_rate), duration=float(r.duration))


def request_from_msg(m: PtzCommand) -> HeadRequest:
    return HeadRequest(mode=m.mode, pan=m.pan, tilt=m.tilt, zoom=m.zoom, pan_rate=m.pan_rate,
                       tilt_rate=m.tilt_rate, zoom_rate=m.zoom_rate, duration=m.duration)


def status_to_msg(s: Status, camera_id: str) -> LeaStatus:
    return LeaStatus(camera_id=camera_id, state=int(s.state), global_target_id=int(s.target_id),
                     track_id=int(s.track_id), decision_step=int(s.decision_step),
                     confidence=float(s.confidence), start_confidence=float(s.start_confidence),
                     best_confidence=float(s.best_confidence), steps=int(s.steps),
                     max_steps=int(s.max_steps), last_action_type=int(s.last_action_type),
                     last_action_duration=float(s.last_action_duration), message=s.message)


# ---- Image -> numpy ----------------------------------------------------------------------

_CHANNELS = {'rgb8': 3, 'bgr8': 3, 'mono8': 1, 'rgba8': 4, 'bgra8': 4}


def image_from_msg(msg: Image) -> np.ndarray:
    """An Image as an HxWx3 uint8 BGR array (the detectors' and features' convention)."""
    enc = msg.encoding.lower()
    if enc not in _CHANNELS:
        raise MessageError(f'Image.encoding {msg.encoding!r} is not supported '
                           f'(use one of {sorted(_CHANNELS)})')
    ch = _CHANNELS[enc]
    if msg.width == 0 or msg.height == 0:
        raise MessageError(f'Image is empty ({msg.width}x{msg.height})')
    if msg.step < msg.width * ch:
        raise MessageError(f'Image.step {msg.step} is smaller than width {msg.width} x {ch} channels')
    buf = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, (bytes, bytearray, memoryview))
                        else msg.data, dtype=np.uint8)
    if buf.size < msg.step * msg.height:
        raise MessageError(f'Image.data has {buf.size} bytes, step x height needs '
                           f'{msg.step * msg.height}')
    rows = buf[:msg.step * msg.height].reshape(msg.height, msg.step)[:, :msg.width * ch]
    img = rows.reshape(msg.height, msg.width, ch)
    if enc == 'rgb8':
        return np.ascontiguousarray(img[:, :, ::-1])
    if enc == 'bgr8':
        return np.ascontiguousarray(img)
    if enc == 'mono8':
        return np.repeat(img, 3, axis=2)
    if enc == 'rgba8':
        return np.ascontiguousarray(img[:, :, 2::-1])
    return np.ascontiguousarray(img[:, :, :3])


def image_to_msg(bgr: np.ndarray, encoding: str = 'bgr8') -> Image:
    if encoding not in ('bgr8', 'rgb8'):
        raise MessageError(f'image_to_msg supports bgr8 and rgb8, not {encoding!r}')
    arr = bgr if encoding == 'bgr8' else bgr[:, :, ::-1]
    arr = np.ascontiguousarray(arr, dtype=np.uint8)
    h, w = arr.shape[:2]
    return Image(height=h, width=w, encoding=encoding, is_bigendian=0, step=w * 3,
                 data=arr.tobytes())
