"""The camera of the paper's tables 6-7, written once: every default head, lens and scenario
camera in the workspace takes its values from here (REP 103 units)."""
from __future__ import annotations

import math

DEG = math.pi / 180.0

PAN_LIMITS = (-175.0 * DEG, 175.0 * DEG)     # rad (table 7: +-175 deg)
TILT_LIMITS = (-35.0 * DEG, 35.0 * DEG)      # rad (table 7: +-35 deg)
MAX_PAN_RATE = 10.0 * DEG                    # rad/s (table 7: 10 deg/s)
MAX_TILT_RATE = 10.0 * DEG                   # rad/s
ZOOM_LIMITS = (1.0, 30.0)                    # optical magnification (table 6: 30x)
HFOV_WIDE = 60.0 * DEG                       # rad, horizontal field of view at zoom_min
ZOOM_TIME = 3.5                              # s, zoom_min -> zoom_max at full zoom speed
SENSOR_SIZE = (1920, 1080)                   # px (width, height): table 6's 1080p sensor
IMAGE_SIZE = (640, 360)                      # px (width, height) of published images
MOUNT_HEIGHT = 6.0                           # m, optical centre above the ground (pole)


def ideal_hfov_tele(hfov_wide: float = HFOV_WIDE, zoom_limits=ZOOM_LIMITS) -> float:
    """Horizontal FOV at zoom_max of an ideal optical zoom: tan(hfov/2) shrinks as 1/zoom."""
    return 2.0 * math.atan(math.tan(hfov_wide / 2.0) * zoom_limits[0] / zoom_limits[1])


HFOV_TELE = ideal_hfov_tele()                # rad, ~2.2 deg
