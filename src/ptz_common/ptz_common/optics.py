"""Calibrated optics: the one zoom -> field-of-view law of the workspace.

The law: ln tan(hfov/2) is piecewise linear in ln zoom between calibration points, clamped at
the ends. For an ideal optical zoom (focal length proportional to magnification) tan(hfov/2)
is exactly tan(hfov_wide/2) * zoom_min / zoom, which this law reproduces from any two points;
a measured lens adds points. The vertical FOV follows from the sensor's aspect ratio (square
pixels). The simulator, the drivers and the LEA's views use it; the simulator's batched worlds
use the same law through ``loglinear()`` coefficients.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import defaults as D


@dataclass(frozen=True)
class Optics:
    """Horizontal FOV against zoom from a calibration table (defaults: the paper's lens)."""
    zoom_points: tuple[float, ...] = D.ZOOM_LIMITS                 # magnification, increasing
    hfov_points: tuple[float, ...] = (D.HFOV_WIDE, D.HFOV_TELE)    # rad, decreasing
    aspect_ratio: float = D.SENSOR_SIZE[0] / D.SENSOR_SIZE[1]      # sensor width / height

    def __post_init__(self):
        zs = tuple(float(z) for z in self.zoom_points)
        hs = tuple(float(h) for h in self.hfov_points)
        object.__setattr__(self, 'zoom_points', zs)
        object.__setattr__(self, 'hfov_points', hs)
        if len(zs) != len(hs) or len(zs) < 2:
            raise ValueError(f'optics: needs two or more points and as many zoom as hfov values '
                             f'(got {len(zs)} zoom, {len(hs)} hfov)')
        if not all(math.isfinite(v) for v in zs + hs):
            raise ValueError('optics: zoom_points and hfov_points must be finite')
        if zs[0] <= 0 or any(b <= a for a, b in zip(zs, zs[1:])):
            raise ValueError(f'optics: zoom_points must be > 0 and strictly increasing, got {list(zs)}')
        if any(not 0 < h < math.pi for h in hs):
            raise ValueError('optics: hfov_points must lie in (0, pi) rad')
        if any(b >= a for a, b in zip(hs, hs[1:])):
            raise ValueError(f'optics: hfov_points must strictly decrease with zoom, got {list(hs)}')
        if not (isinstance(self.aspect_ratio, (int, float)) and self.aspect_ratio > 0):
            raise ValueError(f'optics: aspect_ratio must be > 0, got {self.aspect_ratio}')
        object.__setattr__(self, '_lz', np.log(zs))
        object.__setattr__(self, '_lt', np.log(np.tan(np.asarray(hs) / 2.0)))

    @staticmethod
    def ideal(hfov_wide: float = D.HFOV_WIDE, zoom_limits=D.ZOOM_LIMITS,
              aspect_ratio: float = D.SENSOR_SIZE[0] / D.SENSOR_SIZE[1]) -> 'Optics':
        """An ideal optical zoom over ``zoom_limits`` with ``hfov_wide`` at the wide end."""
        tele = D.ideal_hfov_tele(hfov_wide, zoom_limits)
        return Optics(tuple(zoom_limits), (hfov_wide, tele), aspect_ratio)

    @property
    def zoom_range(self) -> tuple[float, float]:
        return self.zoom_points[0], self.zoom_points[-1]

    def tan_half_hfov(self, zoom):
        """tan(hfov/2) at ``zoom`` (float or array)."""
        t = np.exp(np.interp(np.log(zoom), self._lz, self._lt))
        return float(t) if np.ndim(t) == 0 else t

    def hfov(self, zoom):
        """Horizontal FOV, rad."""
        t = 2.0 * np.arctan(self.tan_half_hfov(zoom))
        return float(t) if np.ndim(t) == 0 else t

    def vfov(self, zoom):
        """Vertical FOV, rad."""
        t = 2.0 * np.arctan(self.tan_half_hfov(zoom) / self.aspect_ratio)
        return float(t) if np.ndim(t) == 0 else t

    def zoom_for_hfov(self, hfov: float) -> float:
        """The magnification that gives ``hfov`` (clamped to the calibrated range)."""
        lt = math.log(math.tan(min(max(hfov, 1e-9), math.pi - 1e-9) / 2.0))
        return float(math.exp(np.interp(lt, self._lt[::-1], self._lz[::-1])))

    def focal_px(self, zoom, width: float):
        """Focal length in pixels of an image ``width`` px wide."""
        return 0.5 * width / self.tan_half_hfov(zoom)

    def loglinear(self) -> tuple[float, float]:
        """(ln tan(hfov_wide/2), d ln tan(hfov/2) / d ln zoom) of a two-point table: the law in
        the form the simulator evaluates for many heads at once (``tan_half_hfov_loglinear``)."""
        if len(self.zoom_points) != 2:
            raise ValueError('optics: the batched simulator needs a two-point (wide, tele) '
                             f'table, got {len(self.zoom_points)} points')
        return float(self._lt[0]), float((self._lt[1] - self._lt[0]) / (self._lz[1] - self._lz[0]))


def tan_half_hfov_loglinear(log_tan_wide, slope, log_zoom, log_zoom_min):
    """``Optics.tan_half_hfov`` of two-point tables, vectorised over heads (arrays broadcast);
    the caller keeps ``log_zoom`` inside the table's range."""
    return np.exp(log_tan_wide + slope * (log_zoom - log_zoom_min))
