"""Parameters both driver nodes share: configured limits, zoom/FOV optics and the mount pose."""
from __future__ import annotations

import math

from ..head_model import Limits, Mount, Optics
from .params import ConfigError, Spec

D = math.radians

LIMIT_SPECS = [
    Spec('pan_min', D(-175.0), 'rad, REP 103: lowest pan any command may reach'),
    Spec('pan_max', D(175.0), 'rad: highest pan'),
    Spec('tilt_min', D(-35.0), 'rad: lowest tilt (negative = below the horizon)'),
    Spec('tilt_max', D(35.0), 'rad: highest tilt'),
    Spec('zoom_min', 1.0, 'magnification: widest zoom allowed'),
    Spec('zoom_max', 30.0, 'magnification: tightest zoom allowed'),
    Spec('max_pan_rate', D(10.0), 'rad/s: pan rates are clamped to this'),
    Spec('max_tilt_rate', D(10.0), 'rad/s: tilt rates are clamped to this'),
]
OPTICS_SPECS = [
    Spec('fov_zoom_points', (1.0, 30.0), 'zoom factors of the FOV calibration table'),
    Spec('hfov_points', (D(60.0), D(2.2)), 'rad: horizontal FOV at each fov_zoom_points entry'),
    Spec('aspect_ratio', 16.0 / 9.0, 'sensor width / height, gives the vertical FOV'),
]
MOUNT_SPECS = [
    Spec('mount_x', 0.0, 'm: optical centre in the world frame'),
    Spec('mount_y', 0.0, 'm'),
    Spec('mount_z', 6.0, 'm: pole height'),
    Spec('mount_yaw', 0.0, 'rad: world yaw of pan = 0, counter-clockwise from +x'),
]
MODEL_SPECS = LIMIT_SPECS + OPTICS_SPECS + MOUNT_SPECS


def build_model(v: dict, where: str = '') -> tuple[Limits, Optics, Mount]:
    try:
        limits = Limits(**{s.name: v[s.name] for s in LIMIT_SPECS})
        optics = Optics(zoom_points=v['fov_zoom_points'], hfov_points=v['hfov_points'],
                        aspect_ratio=v['aspect_ratio'])
        mount = Mount(v['mount_x'], v['mount_y'], v['mount_z'], v['mount_yaw'])
    except ValueError as err:
        raise ConfigError(f'{where}{err}') from None
    return limits, optics, mount
