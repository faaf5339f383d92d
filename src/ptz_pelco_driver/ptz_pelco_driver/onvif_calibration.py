"""Per-camera mapping between REP 103 units and ONVIF's normalised generic spaces.

ONVIF's generic spaces are the camera's own range scaled to [-1, 1] (pan x, tilt y) and [0, 1]
(zoom), with velocities and translations on the same scale. What x = -1 and x = +1 mean is the
vendor's choice, so the calibration names the REP 103 angle at both ends::

    pan  = pan_at_x_minus1  + (x + 1) / 2 * (pan_at_x_plus1  - pan_at_x_minus1)
    tilt = tilt_at_y_minus1 + (y + 1) / 2 * (tilt_at_y_plus1 - tilt_at_y_minus1)

Swapping the two ends inverts the axis. The defaults describe a camera whose x grows to the
right (clockwise from above, the opposite of REP 103) over a full turn and whose y grows upwards
over +-90 deg. Velocity x = 1 is ``pan_speed_at_1`` rad/s in the direction of growing x; zoom
position 0..1 maps to magnification through a table; zoom velocity is PtzCommand.zoom_rate as is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ptz_common import defaults as D

from .tables import Table


def _clamp(v: float, lo: float, hi: float) -> float:
    return min(max(v, lo), hi)


@dataclass(frozen=True)
class OnvifCalibration:
    pan_at_x_minus1: float = math.pi          # rad, REP 103 pan at generic x = -1
    pan_at_x_plus1: float = -math.pi          # rad, at x = +1
    tilt_at_y_minus1: float = -math.pi / 2    # rad, REP 103 tilt at generic y = -1
    tilt_at_y_plus1: float = math.pi / 2      # rad, at y = +1
    pan_speed_at_1: float = D.MAX_PAN_RATE    # rad/s at generic velocity |x| = 1
    tilt_speed_at_1: float = D.MAX_TILT_RATE  # rad/s at |y| = 1
    zoom_norm_points: tuple[float, ...] = (0.0, 1.0)      # generic zoom positions ...
    zoom_factor_points: tuple[float, ...] = D.ZOOM_LIMITS  # ... and their magnification
    zoom_traverse_s: float = D.ZOOM_TIME      # s from wide to tele at zoom velocity 1

    def __post_init__(self):
        for name in ('pan_at_x_minus1', 'pan_at_x_plus1', 'tilt_at_y_minus1', 'tilt_at_y_plus1',
                     'pan_speed_at_1', 'tilt_speed_at_1', 'zoom_traverse_s'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'calibration: {name} must be finite')
        if self.pan_at_x_minus1 == self.pan_at_x_plus1 or self.tilt_at_y_minus1 == self.tilt_at_y_plus1:
            raise ValueError('calibration: the two ends of an axis must map to different angles')
        for name in ('pan_speed_at_1', 'tilt_speed_at_1', 'zoom_traverse_s'):
            if not getattr(self, name) > 0:
                raise ValueError(f'calibration: {name} must be > 0')
        if self.zoom_norm_points[0] < 0 or self.zoom_norm_points[-1] > 1:
            raise ValueError(f'calibration: zoom_norm_points must lie in [0, 1], got {list(self.zoom_norm_points)}')
        table = Table(self.zoom_norm_points, self.zoom_factor_points, name='calibration zoom table')
        if table.ys[0] <= 0 or table.ys[-1] < table.ys[0]:
            raise ValueError('calibration: zoom_factor_points must be positive and increasing')
        object.__setattr__(self, '_zoom', table)

    @property
    def _pan_span(self) -> float:
        return self.pan_at_x_plus1 - self.pan_at_x_minus1

    @property
    def _tilt_span(self) -> float:
        return self.tilt_at_y_plus1 - self.tilt_at_y_minus1

    # positions
    def pan_from_x(self, x: float) -> float:
        return self.pan_at_x_minus1 + (x + 1.0) / 2.0 * self._pan_span

    def pan_to_x(self, pan: float) -> float:
        return _clamp(-1.0 + 2.0 * (pan - self.pan_at_x_minus1) / self._pan_span, -1.0, 1.0)

    def tilt_from_y(self, y: float) -> float:
        return self.tilt_at_y_minus1 + (y + 1.0) / 2.0 * self._tilt_span

    def tilt_to_y(self, tilt: float) -> float:
        return _clamp(-1.0 + 2.0 * (tilt - self.tilt_at_y_minus1) / self._tilt_span, -1.0, 1.0)

    def zoom_from_norm(self, z: float) -> float:
        return self._zoom(z)

    def zoom_to_norm(self, factor: float) -> float:
        return _clamp(self._zoom.inverse(factor), 0.0, 1.0)

    @property
    def zoom_range(self) -> tuple[float, float]:
        return self._zoom.y_range

    # velocities: the sign of the span says which way x grows
    def pan_velocity(self, rate: float) -> float:
        return _clamp(math.copysign(1.0, self._pan_span) * rate / self.pan_speed_at_1, -1.0, 1.0)

    def tilt_velocity(self, rate: float) -> float:
        return _clamp(math.copysign(1.0, self._tilt_span) * rate / self.tilt_speed_at_1, -1.0, 1.0)

    def pan_rate_from_velocity(self, vx: float) -> float:
        return math.copysign(1.0, self._pan_span) * vx * self.pan_speed_at_1

    def tilt_rate_from_velocity(self, vy: float) -> float:
        return math.copysign(1.0, self._tilt_span) * vy * self.tilt_speed_at_1

    # translations and speed caps
    def pan_translation(self, delta: float) -> float:
        return 2.0 * delta / self._pan_span

    def tilt_translation(self, delta: float) -> float:
        return 2.0 * delta / self._tilt_span

    def pan_speed(self, cap: float) -> float:
        """A rad/s cap as the generic speed 0..1 (0 = none given)."""
        return _clamp(cap / self.pan_speed_at_1, 0.0, 1.0)

    def tilt_speed(self, cap: float) -> float:
        return _clamp(cap / self.tilt_speed_at_1, 0.0, 1.0)

    @property
    def max_pan_rate(self) -> float:
        return self.pan_speed_at_1

    @property
    def max_tilt_rate(self) -> float:
        return self.tilt_speed_at_1
