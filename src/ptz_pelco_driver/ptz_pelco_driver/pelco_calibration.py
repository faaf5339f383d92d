"""Per-camera mapping between REP 103 units and a Pelco-D head's raw units.

Angles. The wire carries centidegrees 0..35999. This driver reads them as a signed angle
(values above 18000 are negative, i.e. a negative angle is sent as 36000 - x, which is how most
heads encode tilt below the horizon and pan left of zero) in the head's own frame, where the
position grows with the "right" and "up" commands. Then::

    REP 103 pan  = pan_offset  + (-1 if pan_inverted  else +1) * head pan
    REP 103 tilt = tilt_offset + (-1 if tilt_inverted else +1) * head tilt

An upright head counts pan clockwise seen from above (right = clockwise), the opposite of
REP 103, hence ``pan_inverted`` defaults to true; a head hung upside down flips both axes.
The same sign turns REP 103 rates into "right/left" and "up/down" motion bits.

Speeds. Speed bytes 1..63 map to rad/s through a piecewise-linear table per axis (heads are
rarely linear: measure a few points with a stopwatch); 0xFF (turbo) is used only when
``turbo_pan_speed`` > 0 and the requested rate is closer to it than to the table's top.

Zoom. Raw 0..65535 maps to the magnification factor through another table; zoom motion speed
is Pelco's 0..3 "set zoom speed" scale, driven from PtzCommand.zoom_rate's magnitude.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ptz_common import defaults as D
from ptz_common.angles import wrap

from . import pelco_d as pd
from .tables import Table


@dataclass(frozen=True)
class PelcoCalibration:
    pan_offset: float = 0.0          # rad, REP 103 pan at head pan 0
    tilt_offset: float = 0.0         # rad, REP 103 tilt at head tilt 0
    pan_inverted: bool = True        # head pan grows clockwise from above (upright head)
    tilt_inverted: bool = False      # head tilt grows upwards, 36000 - x below the horizon
    speed_index_points: tuple[float, ...] = (1.0, 63.0)   # speed bytes ...
    pan_speed_points: tuple[float, ...] = (math.radians(0.1), D.MAX_PAN_RATE)    # ... rad/s
    tilt_speed_points: tuple[float, ...] = (math.radians(0.1), D.MAX_TILT_RATE)  # ... rad/s
    turbo_pan_speed: float = 0.0     # rad/s at pan speed 0xFF; 0 = never use turbo
    zoom_raw_points: tuple[float, ...] = (0.0, 65535.0)   # raw zoom positions ...
    zoom_factor_points: tuple[float, ...] = D.ZOOM_LIMITS  # ... to magnification
    zoom_traverse_s: float = D.ZOOM_TIME  # s from wide to tele at zoom speed 3 (predicts zoom travel)

    def __post_init__(self):
        for name in ('pan_offset', 'tilt_offset', 'turbo_pan_speed'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'calibration: {name} must be finite')
        if not self.zoom_traverse_s > 0:
            raise ValueError(f'calibration: zoom_traverse_s must be > 0, got {self.zoom_traverse_s}')
        if self.turbo_pan_speed < 0:
            raise ValueError('calibration: turbo_pan_speed must be >= 0 (0 disables turbo)')
        idx = self.speed_index_points
        if idx[0] < 1 or idx[-1] > pd.MAX_SPEED:
            raise ValueError(f'calibration: speed_index_points must lie in 1..{pd.MAX_SPEED}, got {list(idx)}')
        raw = self.zoom_raw_points
        if raw[0] < 0 or raw[-1] > pd.ZOOM_RAW_MAX:
            raise ValueError(f'calibration: zoom_raw_points must lie in 0..{pd.ZOOM_RAW_MAX}, got {list(raw)}')
        tables = {
            '_pan_speed': Table(idx, self.pan_speed_points, name='calibration pan speed table'),
            '_tilt_speed': Table(idx, self.tilt_speed_points, name='calibration tilt speed table'),
            '_zoom': Table(raw, self.zoom_factor_points, name='calibration zoom table'),
        }
        for name, table in tables.items():
            object.__setattr__(self, name, table)
        for name in ('_pan_speed', '_tilt_speed'):
            if tables[name].ys[0] <= 0 or tables[name].ys[-1] < tables[name].ys[0]:
                raise ValueError(f'calibration: {name[1:]} points must be positive and increasing')
        if self.zoom_factor_points[0] <= 0 or self.zoom_factor_points[-1] < self.zoom_factor_points[0]:
            raise ValueError('calibration: zoom_factor_points must be positive and increasing')

    @property
    def pan_sign(self) -> int:
        return -1 if self.pan_inverted else 1

    @property
    def tilt_sign(self) -> int:
        return -1 if self.tilt_inverted else 1

    # ---- positions ------------------------------------------------------------------------
    def pan_from_wire(self, centideg: int) -> float:
        head = math.radians(pd.signed_centideg(centideg) / 100.0)
        return wrap(self.pan_offset + self.pan_sign * head)

    def tilt_from_wire(self, centideg: int) -> float:
        head = math.radians(pd.signed_centideg(centideg) / 100.0)
        return wrap(self.tilt_offset + self.tilt_sign * head)

    def pan_to_wire(self, pan: float) -> int:
        head = self.pan_sign * wrap(pan - self.pan_offset)
        return pd.wrap_centideg(int(round(math.degrees(head) * 100.0)))

    def tilt_to_wire(self, tilt: float) -> int:
        head = self.tilt_sign * wrap(tilt - self.tilt_offset)
        return pd.wrap_centideg(int(round(math.degrees(head) * 100.0)))

    def zoom_from_raw(self, raw: int) -> float:
        return self._zoom(raw)

    def zoom_to_raw(self, factor: float) -> int:
        return int(round(self._zoom.inverse(factor)))

    @property
    def zoom_range(self) -> tuple[float, float]:
        return self._zoom.y_range

    def zoom_raw_rate(self, speed: int) -> float:
        """Raw zoom units per second at Pelco zoom speed 0..3."""
        span = self.zoom_raw_points[-1] - self.zoom_raw_points[0]
        return span / self.zoom_traverse_s * (speed + 1) / (pd.ZOOM_SPEED_MAX + 1)

    # ---- speeds ---------------------------------------------------------------------------
    @property
    def max_pan_rate(self) -> float:
        return max(self._pan_speed.ys[-1], self.turbo_pan_speed)

    @property
    def max_tilt_rate(self) -> float:
        return self._tilt_speed.ys[-1]

    @staticmethod
    def _code(table: Table, rate: float, at_most: bool = False) -> tuple[int, float]:
        """(speed byte 0..63, the rate it gives) nearest to |rate|, or with ``at_most`` the
        fastest not above it; 0 when below half the slowest speed (``at_most``: below it)."""
        mag = abs(rate)
        lo, hi = int(math.ceil(table.xs[0])), int(table.xs[-1])
        if at_most:
            if mag < table.ys[0]:
                return 0, 0.0
            index = min(max(int(math.floor(table.inverse(mag))), lo), hi)
            # a curved table may put the floor of the inverse one byte too high or too low
            while index > lo and table(index) > mag:
                index -= 1
            while index < hi and table(index + 1) <= mag:
                index += 1
            return index, table(index)
        if mag < table.ys[0] / 2.0:
            return 0, 0.0
        index = min(max(int(round(table.inverse(mag))), lo), hi)
        # rounding in index space may pick the farther neighbour on a curved table
        best = min((i for i in (index - 1, index, index + 1)
                    if table.xs[0] <= i <= table.xs[-1]), key=lambda i: abs(table(i) - mag))
        return best, table(best)

    def pan_motion(self, rate: float, at_most: bool = False) -> tuple[int, bool, float]:
        """REP 103 pan rate -> (signed speed byte for ``pelco_d.move``, turbo, achieved REP 103
        rate); ``at_most``: never faster than ``rate`` (and so never turbo)."""
        direction = self.pan_sign * (1 if rate > 0 else -1)
        index, achieved = self._code(self._pan_speed, rate, at_most)
        if not at_most and self.turbo_pan_speed > 0 and abs(rate) > self._pan_speed.ys[-1] \
                and abs(abs(rate) - self.turbo_pan_speed) < abs(abs(rate) - achieved):
            return direction, True, math.copysign(self.turbo_pan_speed, rate)
        if index == 0:
            return 0, False, 0.0
        return direction * index, False, math.copysign(achieved, rate)

    def tilt_motion(self, rate: float, at_most: bool = False) -> tuple[int, float]:
        """REP 103 tilt rate -> (signed speed byte, achieved REP 103 rate); ``at_most``: never
        faster than ``rate``."""
        index, achieved = self._code(self._tilt_speed, rate, at_most)
        if index == 0:
            return 0, 0.0
        return self.tilt_sign * (1 if rate > 0 else -1) * index, math.copysign(achieved, rate)

    @staticmethod
    def zoom_motion(fraction: float) -> tuple[int, int]:
        """PtzCommand.zoom_rate (-1 wide .. +1 tele) -> (direction -1/0/+1, Pelco zoom speed
        0..3)."""
        mag = min(abs(fraction), 1.0)
        if mag < 1e-3:
            return 0, 0
        return (1 if fraction > 0 else -1), max(0, math.ceil(mag * (pd.ZOOM_SPEED_MAX + 1)) - 1)
