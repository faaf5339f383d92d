"""LeaStatus <- executor Status, and sensor_msgs/Image <-> HxWx3 uint8 BGR arrays (the
detectors' and features' convention; cv_bridge is not on PyPI). Bad messages raise
``ptz_common.ros.MessageError`` naming the field."""
from __future__ import annotations

import array

import cv2
import numpy as np
from ptz_common.ros import MessageError
from ptz_interfaces.msg import LeaStatus
from sensor_msgs.msg import Image

from ..executor import Status


def status_to_msg(s: Status, camera_id: str) -> LeaStatus:
    return LeaStatus(camera_id=camera_id, state=int(s.state), global_target_id=int(s.target_id),
                     track_id=int(s.track_id), decision_step=int(s.decision_step),
                     confidence=float(s.confidence), start_confidence=float(s.start_confidence),
                     best_confidence=float(s.best_confidence), steps=int(s.steps),
                     max_steps=int(s.max_steps), last_action_type=int(s.last_action_type),
                     last_action_duration=float(s.last_action_duration), message=s.message)


_CHANNELS = {'rgb8': 3, 'bgr8': 3, 'mono8': 1, 'rgba8': 4, 'bgra8': 4}


def check_image(msg: Image) -> int:
    """Raise MessageError for an Image that cannot be converted; its channel count otherwise.
    Cheap (no pixel is touched), so lea_node checks every image on arrival and converts only
    the ones it processes."""
    enc = msg.encoding.lower()
    if enc not in _CHANNELS:
        raise MessageError(f'Image.encoding {msg.encoding!r} is not supported '
                           f'(use one of {sorted(_CHANNELS)})')
    ch = _CHANNELS[enc]
    if msg.width == 0 or msg.height == 0:
        raise MessageError(f'Image is empty ({msg.width}x{msg.height})')
    if msg.step < msg.width * ch:
        raise MessageError(f'Image.step {msg.step} is smaller than width {msg.width} x {ch} channels')
    if len(msg.data) < msg.step * msg.height:
        raise MessageError(f'Image.data has {len(msg.data)} bytes, step x height needs '
                           f'{msg.step * msg.height}')
    return ch


# OpenCV's channel swaps give the same bytes as numpy's reversed-channel copies, much faster: a
# 640x360 rgb8 frame took 0.02 ms here, against 2.1 ms for bytes(data) plus img[:, :, ::-1].
_TO_BGR = {'rgb8': cv2.COLOR_RGB2BGR, 'mono8': cv2.COLOR_GRAY2BGR, 'rgba8': cv2.COLOR_RGBA2BGR,
           'bgra8': cv2.COLOR_BGRA2BGR}


def image_from_msg(msg: Image) -> np.ndarray:
    """An Image as an HxWx3 uint8 BGR array."""
    ch = check_image(msg)
    enc = msg.encoding.lower()
    data = msg.data
    # rclpy gives uint8[] as an array.array: numpy reads its buffer in place (no bytes() copy).
    buf = np.frombuffer(data if isinstance(data, (bytes, bytearray, memoryview, array.array))
                        else bytes(data), dtype=np.uint8)
    rows = buf[:msg.step * msg.height].reshape(msg.height, msg.step)[:, :msg.width * ch]
    img = rows.reshape(msg.height, msg.width, ch)
    if enc == 'bgr8':
        return np.ascontiguousarray(img)
    return cv2.cvtColor(img, _TO_BGR[enc])


def image_to_msg(bgr: np.ndarray, encoding: str = 'bgr8') -> Image:
    if encoding not in ('bgr8', 'rgb8'):
        raise MessageError(f'image_to_msg supports bgr8 and rgb8, not {encoding!r}')
    arr = bgr if encoding == 'bgr8' else bgr[:, :, ::-1]
    arr = np.ascontiguousarray(arr, dtype=np.uint8)
    h, w = arr.shape[:2]
    return Image(height=h, width=w, encoding=encoding, is_bigendian=0, step=w * 3,
                 data=arr.tobytes())
