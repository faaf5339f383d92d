"""What a head is: its limits, where it is mounted, and its measured state (PtzState, ROS-free).

``HeadState`` mirrors ``ptz_interfaces/msg/PtzState`` field for field (flat, as the message),
so ``ptz_common.ros.ptz.state_to_msg`` / ``state_from_msg`` are a plain field copy. The
simulator, the drivers, the LEA and the planner all read heads through it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import defaults as D
from .angles import wrap

STATUS_OK = 0       # head answers and state is fresh
STATUS_STALE = 1    # no fresh position reading within the driver's timeout
STATUS_FAULT = 2    # link down or device fault; see status_message

# Plausibility bounds of a head state, far outside any real head or site: values beyond them
# are a corrupt message or a wrong unit, and squared distances or exponentials of them
# overflow downstream (a 1e300 m mount gave inf in the planner's graph).
WORLD_EXTENT = 1e6       # m, |x| and |y| of a mount or a ground point from the world origin
MAX_HEIGHT = 1e4         # m, |z| of a mount
MAX_RATE = 100.0         # rad/s, |pan_rate|, |tilt_rate| and the top rates
MAX_ZOOM = 1e4           # magnification
MAX_ZOOM_RATE = 10.0     # |zoom_rate|, in fractions of the zoom speed (nominally within 1)


def _finite(owner: str, **values) -> None:
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f'{owner}: {name} must be a finite number, got {value!r}')


class _Ranges:
    """(min, max) pairs of the flat limit fields that HeadLimits and HeadState share."""
    __slots__ = ()

    @property
    def pan_limits(self) -> tuple[float, float]:
        return self.pan_min, self.pan_max

    @property
    def tilt_limits(self) -> tuple[float, float]:
        return self.tilt_min, self.tilt_max

    @property
    def zoom_limits(self) -> tuple[float, float]:
        return self.zoom_min, self.zoom_max


@dataclass(frozen=True)
class HeadLimits(_Ranges):
    """Configured limits, REP 103 units. Every command is clamped to them; on hardware they
    should sit inside the head's own hard stops."""
    pan_min: float = D.PAN_LIMITS[0]        # rad
    pan_max: float = D.PAN_LIMITS[1]        # rad
    tilt_min: float = D.TILT_LIMITS[0]      # rad
    tilt_max: float = D.TILT_LIMITS[1]      # rad
    zoom_min: float = D.ZOOM_LIMITS[0]      # magnification
    zoom_max: float = D.ZOOM_LIMITS[1]      # magnification
    max_pan_rate: float = D.MAX_PAN_RATE    # rad/s
    max_tilt_rate: float = D.MAX_TILT_RATE  # rad/s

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
        if self.max_pan_rate > MAX_RATE or self.max_tilt_rate > MAX_RATE:
            raise ValueError(f'limits: max_pan_rate and max_tilt_rate must be <= {MAX_RATE} rad/s, got '
                             f'{self.max_pan_rate}, {self.max_tilt_rate}')
        if self.zoom_max > MAX_ZOOM:
            raise ValueError(f'limits: zoom_max must be <= {MAX_ZOOM:g}, got {self.zoom_max}')

    def clamp_pan(self, value: float) -> float:
        return min(max(value, self.pan_min), self.pan_max)

    def clamp_tilt(self, value: float) -> float:
        return min(max(value, self.tilt_min), self.tilt_max)

    def clamp_zoom(self, value: float) -> float:
        return min(max(value, self.zoom_min), self.zoom_max)


@dataclass(frozen=True)
class Mount:
    """Where the head sits in the world frame (PtzState.mount_position / mount_yaw)."""
    x: float = 0.0                  # m
    y: float = 0.0                  # m
    z: float = D.MOUNT_HEIGHT       # m, optical centre above the ground
    yaw: float = 0.0                # rad, world yaw of pan = 0, counter-clockwise from +x

    def __post_init__(self):
        _finite('mount', x=self.x, y=self.y, z=self.z, yaw=self.yaw)

    @property
    def position(self) -> tuple[float, float, float]:
        return self.x, self.y, self.z


@dataclass(frozen=True)
class HeadState(_Ranges):
    """One PtzState. Defaults are a still head of the paper's camera at the origin."""
    pan: float = 0.0               # rad, relative to the mount heading
    tilt: float = 0.0              # rad, relative to horizontal
    zoom: float = D.ZOOM_LIMITS[0]  # magnification
    pan_rate: float = 0.0          # rad/s, current (signed)
    tilt_rate: float = 0.0         # rad/s
    zoom_rate: float = 0.0         # fraction of full zoom speed, current (signed, + = tele)
    hfov: float = D.HFOV_WIDE      # rad, horizontal field of view now
    vfov: float = 2.0 * math.atan(math.tan(D.HFOV_WIDE / 2) * D.SENSOR_SIZE[1] / D.SENSOR_SIZE[0])
    moving: bool = False
    pan_min: float = D.PAN_LIMITS[0]
    pan_max: float = D.PAN_LIMITS[1]
    tilt_min: float = D.TILT_LIMITS[0]
    tilt_max: float = D.TILT_LIMITS[1]
    zoom_min: float = D.ZOOM_LIMITS[0]
    zoom_max: float = D.ZOOM_LIMITS[1]
    max_pan_rate: float = D.MAX_PAN_RATE
    max_tilt_rate: float = D.MAX_TILT_RATE
    mount_x: float = 0.0           # m
    mount_y: float = 0.0           # m
    mount_z: float = D.MOUNT_HEIGHT  # m
    mount_yaw: float = 0.0         # rad, world yaw of pan = 0
    camera_id: str = ''
    stamp: float = 0.0             # s, time of the reading
    status: int = STATUS_OK
    status_message: str = ''

    @staticmethod
    def of(limits: HeadLimits, mount: Mount, **pose) -> 'HeadState':
        """A state from a head's limits and mount plus pose/rate/fov/meta fields."""
        return HeadState(pan_min=limits.pan_min, pan_max=limits.pan_max, tilt_min=limits.tilt_min,
                         tilt_max=limits.tilt_max, zoom_min=limits.zoom_min,
                         zoom_max=limits.zoom_max, max_pan_rate=limits.max_pan_rate,
                         max_tilt_rate=limits.max_tilt_rate, mount_x=mount.x, mount_y=mount.y,
                         mount_z=mount.z, mount_yaw=mount.yaw, **pose)

    def validate(self) -> None:
        """Raise ValueError unless the state can be used to aim and to cast rays."""
        for name in ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'hfov', 'vfov',
                     'mount_yaw', 'mount_x', 'mount_y', 'mount_z'):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ValueError(f'head state {name} is not finite: {v}')
        bounds = (('pan', 2 * math.pi), ('mount_yaw', 2 * math.pi), ('tilt', math.pi),
                  ('pan_rate', MAX_RATE), ('tilt_rate', MAX_RATE), ('zoom_rate', MAX_ZOOM_RATE),
                  ('mount_x', WORLD_EXTENT), ('mount_y', WORLD_EXTENT), ('mount_z', MAX_HEIGHT))
        for name, bound in bounds:
            if abs(getattr(self, name)) > bound:
                raise ValueError(f'head state |{name}| must be <= {bound:g}, got {getattr(self, name)}')
        if not (0 < self.hfov < math.pi and 0 < self.vfov < math.pi):
            raise ValueError(f'head state fov must be in (0, pi): hfov {self.hfov}, vfov {self.vfov}')
        if not 0 < self.zoom <= MAX_ZOOM:
            raise ValueError(f'head state zoom must be in (0, {MAX_ZOOM:g}], got {self.zoom}')
        # The limits and top rates too: the planner's features divide by their ranges (a zero
        # or NaN range gave NaN features that flowed through message passing).
        try:
            _ = self.limits
        except ValueError as exc:
            raise ValueError(f'head state {exc}') from None

    @property
    def yaw(self) -> float:
        """World yaw of the optical axis."""
        return wrap(self.mount_yaw + self.pan)

    @property
    def mount_position(self) -> tuple[float, float, float]:
        return self.mount_x, self.mount_y, self.mount_z

    @property
    def mount(self) -> Mount:
        return Mount(self.mount_x, self.mount_y, self.mount_z, self.mount_yaw)

    @property
    def limits(self) -> HeadLimits:
        return HeadLimits(self.pan_min, self.pan_max, self.tilt_min, self.tilt_max,
                          self.zoom_min, self.zoom_max, self.max_pan_rate, self.max_tilt_rate)

    def aim(self, bearing: float, elevation: float) -> tuple[float, float]:
        """(pan, tilt) that put a world direction on the optical axis, clamped to the limits."""
        pan = min(max(wrap(bearing - self.mount_yaw), self.pan_min), self.pan_max)
        return pan, min(max(elevation, self.tilt_min), self.tilt_max)
