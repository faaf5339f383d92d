"""LeaStatus <- executor Status, and sensor_msgs/Image <-> HxWx3 uint8 BGR arrays (the
detectors' and features' convention; cv_bridge is not on PyPI). Bad messages raise
``ptz_common.ros.MessageError`` naming the field."""
from __future__ import annotations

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


def image_from_msg(msg: Image) -> np.ndarray:
    """An Image as an HxWx3 uint8 BGR array."""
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
