"""What every driver knows about its head besides the protocol: configured mechanical limits,
the zoom-to-field-of-view calibration and the mount pose."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .tables import Table


def _finite(owner: str, **values) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f'{owner}: {name} must be finite, got {value}')


@dataclass(frozen=True)
class Limits:
    """Configured limits, REP 103 units. Every command is clamped to them; they should sit
    inside the head's own hard stops."""
    pan_min: float = math.radians(-175.0)   # rad (paper table 7: +-175 deg)
    pan_max: float = math.radians(175.0)    # rad
    tilt_min: float = math.radians(-35.0)   # rad (table 7: +-35 deg)
    tilt_max: float = math.radians(35.0)    # rad
    zoom_min: float = 1.0                   # magnification
    zoom_max: float = 30.0                  # magnification (table 6: 30x optical)
    max_pan_rate: float = math.radians(10.0)   # rad/s (table 7: 10 deg/s)
    max_tilt_rate: float = math.radians(10.0)  # rad/s

    def __post_init__(self):
        _finite('limits', **{k: getattr(self, k) for k in self.__dataclass_fields__})
        for lo, hi in (('pan_min', 'pan_max'), ('tilt_min', 'tilt_max'), ('zoom_min', 'zoom_max')):
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f'limits: {lo} ({getattr(self, lo)}) must be < {hi} ({getattr(self, hi)})')
        if not (-math.pi <= self.pan_min and self.pan_max <= math.pi):
            raise ValueError('limits: pan_min/pan_max must lie within [-pi, pi] rad')
        if not (-math.pi / 2 <= self.tilt_min and self.tilt_max <= math.pi / 2):
            raise ValueError('limits: tilt_min/tilt_max must lie within [-pi/2, pi/2] rad')
        if self.zoom_min <= 0:
            raise ValueError(f'limits: zoom_min must be > 0, got {self.zoom_min}')
        if self.max_pan_rate <= 0 or self.max_tilt_rate <= 0:
            raise ValueError('limits: max_pan_rate and max_tilt_rate must be > 0')

    def clamp_pan(self, value: float) -> float:
        return min(max(value, self.pan_min), self.pan_max)

    def clamp_tilt(self, value: float) -> float:
        return min(max(value, self.tilt_min), self.tilt_max)

    def clamp_zoom(self, value: float) -> float:
        return min(max(value, self.zoom_min), self.zoom_max)


@dataclass(frozen=True)
class Optics:
    """Horizontal field of view against zoom. Between the points the focal length (1/tan of
    half the FOV) is interpolated linearly, which is exact for an ideal zoom lens; the vertical
    FOV follows from the sensor's aspect ratio."""
    zoom_points: tuple[float, ...] = (1.0, 30.0)
    hfov_points: tuple[float, ...] = (math.radians(60.0), math.radians(2.2))   # rad
    aspect_ratio: float = 16.0 / 9.0     # sensor width / height (1920 x 1080)

    def __post_init__(self):
        if any(not 0 < h < math.pi for h in self.hfov_points):
            raise ValueError('optics: hfov_points must lie in (0, pi) rad')
        if not self.aspect_ratio > 0:
            raise ValueError(f'optics: aspect_ratio must be > 0, got {self.aspect_ratio}')
        focal = tuple(1.0 / math.tan(h / 2.0) for h in self.hfov_points)
        object.__setattr__(self, '_focal', Table(self.zoom_points, focal, name='optics zoom->fov'))

    def hfov(self, zoom: float) -> float:
        return 2.0 * math.atan(1.0 / self._focal(zoom))

    def vfov(self, zoom: float) -> float:
        return 2.0 * math.atan(math.tan(self.hfov(zoom) / 2.0) / self.aspect_ratio)


@dataclass(frozen=True)
class Mount:
    """Where the head sits in the world frame (for PtzState.mount_position / mount_yaw)."""
    x: float = 0.0      # m
    y: float = 0.0      # m
    z: float = 6.0      # m, pole height
    yaw: float = 0.0    # rad, world yaw of pan = 0, counter-clockwise from +x

    def __post_init__(self):
        _finite('mount', x=self.x, y=self.y, z=self.z, yaw=self.yaw)
