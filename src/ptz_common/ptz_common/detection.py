"""One detected box in one camera image, ROS-free: the mirror of ptz_interfaces/msg/Detection.

Every detector backend (the simulator's modelled detector, ONNX, HOG) produces these; the LEA's
policy, comparator and evaluation and the planner's association work on them, and
``ptz_common.ros.detection`` converts them at the nodes' boundary.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .camera_model import PinholeView
from .head import HeadState

NO_ID = -1
# px: no image side, box centre or box size beyond this is real (a 100k-pixel frame), so such
# a value is a corrupt message, not a detection.
MAX_PIXELS = 1e5


class DetectionError(ValueError):
    """A detection that cannot be right (non-finite box, empty image); names the field."""


@dataclass
class Detection:
    class_name: str
    confidence: float            # detector score, 0..1
    cx: float                    # px, box centre, origin top-left, x right, y down
    cy: float
    width: float                 # px
    height: float
    image_width: int             # px, size of the image the box refers to
    image_height: int
    truncated: bool = False      # box touches the image border
    truth_id: int = NO_ID        # simulator ground truth (metrics only); NO_ID on real detectors
    track_id: int = NO_ID        # per-camera track id
    feature: np.ndarray | None = None   # L2-normalised appearance feature
    bearing: float = math.nan    # rad, world yaw of the ray through the box centre
    elevation: float = math.nan  # rad
    ground: tuple[float, float, float] | None = None  # m, the foot point on z = 0
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if not (0 < self.image_width <= MAX_PIXELS and 0 < self.image_height <= MAX_PIXELS):
            raise DetectionError(f'detection image size must be positive and at most '
                                 f'{MAX_PIXELS:g} px, got {self.image_width}x{self.image_height}')
        for name in ('confidence', 'cx', 'cy', 'width', 'height'):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise DetectionError(f'detection {name} is not finite: {v}')
            if abs(v) > MAX_PIXELS:
                raise DetectionError(f'detection |{name}| must be <= {MAX_PIXELS:g}, got {v}')
        if self.width < 0 or self.height < 0:
            raise DetectionError(f'detection size must be >= 0, got {self.width}x{self.height}')

    # Paper eq. 2-3, normalised by the frame size so they do not depend on the resolution.
    @property
    def x_offset(self) -> float:
        return (self.cx - self.image_width / 2.0) / self.image_width

    @property
    def y_offset(self) -> float:
        return (self.cy - self.image_height / 2.0) / self.image_height

    @property
    def area_ratio(self) -> float:
        return (self.width * self.height) / float(self.image_width * self.image_height)

    @property
    def has_ray(self) -> bool:
        return math.isfinite(self.bearing) and math.isfinite(self.elevation)

    @property
    def box_xyxy(self) -> tuple[float, float, float, float]:
        return (self.cx - self.width / 2, self.cy - self.height / 2,
                self.cx + self.width / 2, self.cy + self.height / 2)

    def with_(self, **changes) -> 'Detection':
        return replace(self, **changes)


def touches_border(x1: float, y1: float, x2: float, y2: float, width: int, height: int,
                   margin: float = 1.0) -> bool:
    return x1 <= margin or y1 <= margin or x2 >= width - margin or y2 >= height - margin


def from_xyxy(class_name: str, confidence: float, box, width: int, height: int,
              **kw) -> Detection:
    """A detection from corner coordinates, clipped to the image."""
    x1, y1, x2, y2 = (float(v) for v in box)
    x1, x2 = max(0.0, min(x1, width)), max(0.0, min(x2, width))
    y1, y2 = max(0.0, min(y1, height)), max(0.0, min(y2, height))
    return Detection(class_name=class_name, confidence=float(confidence),
                     cx=(x1 + x2) / 2, cy=(y1 + y2) / 2, width=x2 - x1, height=y2 - y1,
                     image_width=int(width), image_height=int(height),
                     truncated=touches_border(x1, y1, x2, y2, width, height), **kw)


def annotate_rays(head: HeadState, detections: list[Detection]) -> list[Detection]:
    """Detections with the bearing and elevation of the ray through the box centre, and the
    ground point of the ray through the middle of the box's bottom edge: a standing target's
    foot, the one pixel that lies on the ground plane (the centre ray would hit the ground
    behind it). A box cut by the bottom border has no reliable foot and gets no ground point.
    """
    out, views = [], {}
    for det in detections:
        size = (det.image_width, det.image_height)
        pv = views.get(size) or views.setdefault(size, PinholeView.from_state(head, *size))
        bottom = det.cy + det.height / 2
        b, e, g, hits = pv.rays(np.array([det.cx, det.cx]), np.array([det.cy, bottom]))
        foot = None
        if bottom < det.image_height - 1.0 and bool(hits[1]):
            foot = (float(g[1, 0]), float(g[1, 1]), 0.0)
        out.append(det.with_(bearing=float(b[0]), elevation=float(e[0]), ground=foot))
    return out
