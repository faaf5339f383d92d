"""The LEA's own detection record: one box in one image, from any detector backend.

It mirrors ptz_interfaces/msg/Detection field for field (the node converts at its boundary), so
the policy, comparator and evaluation work on plain Python objects and never need ROS.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

NO_ID = -1


class DetectorError(ValueError):
    """Bad detector configuration or input: the message names what is wrong."""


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
    truth_id: int = NO_ID        # simulator ground truth; NO_ID on real detectors
    track_id: int = NO_ID        # per-camera track id
    feature: np.ndarray | None = None   # L2-normalised appearance feature
    bearing: float = math.nan    # rad, world yaw of the ray through the box centre
    elevation: float = math.nan  # rad
    ground: tuple[float, float, float] | None = None  # m, where that ray meets z = 0
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.image_width <= 0 or self.image_height <= 0:
            raise DetectorError(f'detection image size must be positive, got '
                                f'{self.image_width}x{self.image_height}')
        for name in ('confidence', 'cx', 'cy', 'width', 'height'):
            if not math.isfinite(getattr(self, name)):
                raise DetectorError(f'detection {name} is not finite: {getattr(self, name)}')
        if self.width < 0 or self.height < 0:
            raise DetectorError(f'detection size must be >= 0, got {self.width}x{self.height}')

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
