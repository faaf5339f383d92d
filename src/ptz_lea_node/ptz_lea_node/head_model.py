"""What the LEA assumes about the head it drives, read from the PtzState it receives.

PtzState reports the zoom limits, the top pan/tilt rates and the field of view *now*, but not
the lens' zoom -> FOV table. The LEA therefore assumes an ideal optical zoom, the law
``ptz_common.optics`` uses for a two-point table: tan(hfov/2) is inversely proportional to the
magnification, so the field of view at the wide end is

    tan(hfov_wide / 2) = tan(hfov / 2) * zoom / zoom_min

and the aspect ratio is tan(hfov/2) / tan(vfov/2). On a real lens whose calibration deviates
from the ideal law the model is exact at the current zoom and approximate elsewhere, which is
what the rule controller and the search view need (they re-read the state every decision).
The zoom traverse time is not in PtzState; it is a parameter (``rule_zoom_time``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from ptz_common import defaults as D
from ptz_common.head import HeadState
from ptz_common.optics import Optics


@dataclass(frozen=True)
class HeadModel:
    """Defaults: the paper's camera (tables 6-7, ``ptz_common.defaults``)."""
    zoom_limits: tuple[float, float] = D.ZOOM_LIMITS
    zoom_time: float = D.ZOOM_TIME          # s, zoom_min -> zoom_max at full zoom speed
    hfov_wide: float = D.HFOV_WIDE          # rad at zoom_min
    max_pan_rate: float = D.MAX_PAN_RATE    # rad/s
    max_tilt_rate: float = D.MAX_TILT_RATE  # rad/s
    aspect: float = D.SENSOR_SIZE[0] / D.SENSOR_SIZE[1]   # image width / height

    def __post_init__(self):
        if not self.zoom_time > 0:
            raise ValueError(f'head model zoom_time must be > 0 s, got {self.zoom_time}')

    @staticmethod
    def from_state(head: HeadState, zoom_time: float = D.ZOOM_TIME) -> 'HeadModel':
        """The model of a head as its state reports it (see the module text for the law)."""
        t = math.tan(head.hfov / 2)
        return HeadModel(zoom_limits=head.zoom_limits, zoom_time=zoom_time,
                         hfov_wide=2 * math.atan(t * head.zoom / head.zoom_min),
                         max_pan_rate=head.max_pan_rate, max_tilt_rate=head.max_tilt_rate,
                         aspect=t / math.tan(head.vfov / 2))

    @cached_property
    def optics(self) -> Optics:
        return Optics.ideal(self.hfov_wide, self.zoom_limits, self.aspect)

    def zoom(self, zoom_fraction: float) -> float:
        """Magnification at a zoom position (0 = wide end, 1 = tele end, log scale)."""
        lo, hi = self.zoom_limits
        return lo * (hi / lo) ** zoom_fraction

    def hfov(self, zoom_fraction: float) -> float:
        return self.optics.hfov(self.zoom(zoom_fraction))

    def vfov(self, zoom_fraction: float) -> float:
        return self.optics.vfov(self.zoom(zoom_fraction))
