"""Synthetic head states and frames for the LEA's unit tests: the paper's camera at the origin
(6 m pole, mount heading +x) and a person seen at a world direction."""
import math

from ptz_common.camera_model import PinholeView
from ptz_common.detection import Detection, annotate_rays
from ptz_common.head import HeadState

DEG = math.pi / 180


def make_head(pan=0.0, tilt=0.0, zoom=1.0, moving=False, stamp=0.0):
    t = math.tan(30 * DEG) / zoom
    return HeadState(pan=pan, tilt=tilt, zoom=zoom, hfov=2 * math.atan(t),
                     vfov=2 * math.atan(t * 9 / 16), mount_yaw=0.0, mount_x=0, mount_y=0,
                     mount_z=6, pan_min=-175 * DEG, pan_max=175 * DEG, tilt_min=-35 * DEG,
                     tilt_max=35 * DEG, zoom_min=1.0, zoom_max=30.0, moving=moving, stamp=stamp,
                     camera_id='cam0')


def frame(head, bearing, elevation, conf, truth=5, size_px=20):
    """A detection of a target at (bearing, elevation) seen from ``head``, or [] if outside."""
    x, y = PinholeView.from_state(head).offsets(bearing, elevation)
    if x is None or abs(x) > 0.5 or abs(y) > 0.5:
        return []
    d = Detection('person', conf, cx=(x + 0.5) * 640, cy=(y + 0.5) * 360, width=size_px / 3,
                  height=size_px, image_width=640, image_height=360, truth_id=truth)
    return annotate_rays(head, [d])
