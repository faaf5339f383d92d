"""Parameters both driver nodes share: configured limits, zoom/FOV optics and the mount pose.

Their defaults are the paper's camera as ptz_common.defaults writes it (the one copy in the
workspace); config/*.yaml repeats them for the reader and a test keeps the two equal."""
from __future__ import annotations

from ptz_common import defaults as D
from ptz_common.head import HeadLimits, Mount
from ptz_common.optics import Optics

from .params import ConfigError, Spec

LIMIT_SPECS = [
    Spec('pan_min', D.PAN_LIMITS[0], 'rad, REP 103: lowest pan any command may reach'),
    Spec('pan_max', D.PAN_LIMITS[1], 'rad: highest pan'),
    Spec('tilt_min', D.TILT_LIMITS[0], 'rad: lowest tilt (negative = below the horizon)'),
    Spec('tilt_max', D.TILT_LIMITS[1], 'rad: highest tilt'),
    Spec('zoom_min', D.ZOOM_LIMITS[0], 'magnification: widest zoom allowed'),
    Spec('zoom_max', D.ZOOM_LIMITS[1], 'magnification: tightest zoom allowed'),
    Spec('max_pan_rate', D.MAX_PAN_RATE, 'rad/s: pan rates are clamped to this'),
    Spec('max_tilt_rate', D.MAX_TILT_RATE, 'rad/s: tilt rates are clamped to this'),
]
OPTICS_SPECS = [
    Spec('fov_zoom_points', D.ZOOM_LIMITS, 'zoom factors of the FOV calibration table'),
    Spec('hfov_points', (D.HFOV_WIDE, D.HFOV_TELE),
         'rad: horizontal FOV at each fov_zoom_points entry (ln tan(hfov/2) is interpolated '
         'linearly in ln zoom)'),
    Spec('aspect_ratio', D.SENSOR_SIZE[0] / D.SENSOR_SIZE[1],
         'sensor width / height, gives the vertical FOV'),
]
MOUNT_SPECS = [
    Spec('mount_x', 0.0, 'm: optical centre in the world frame'),
    Spec('mount_y', 0.0, 'm'),
    Spec('mount_z', D.MOUNT_HEIGHT, 'm: optical centre above the ground (pole height)'),
    Spec('mount_yaw', 0.0, 'rad: world yaw of pan = 0, counter-clockwise from +x'),
]
MODEL_SPECS = LIMIT_SPECS + OPTICS_SPECS + MOUNT_SPECS


def build_model(v: dict, where: str = '') -> tuple[HeadLimits, Optics, Mount]:
    try:
        limits = HeadLimits(**{s.name: v[s.name] for s in LIMIT_SPECS})
        optics = Optics(zoom_points=v['fov_zoom_points'], hfov_points=v['hfov_points'],
                        aspect_ratio=v['aspect_ratio'])
        mount = Mount(v['mount_x'], v['mount_y'], v['mount_z'], v['mount_yaw'])
    except ValueError as err:
        raise ConfigError(f'{where}{err}') from None
    return limits, optics, mount
