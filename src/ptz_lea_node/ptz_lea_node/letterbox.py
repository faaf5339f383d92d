"""Letterbox pre-processing for single-stage detectors: resize keeping the aspect ratio, pad
to the network's input size, and the inverse mapping of boxes back to the original image."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

PAD_VALUE = 114  # the grey both YOLOX and Ultralytics pad with


@dataclass(frozen=True)
class Letterbox:
    scale: float        # network px per original px
    pad_x: float        # network px added on the left
    pad_y: float        # network px added on the top
    width: int          # original image size
    height: int

    def to_original(self, boxes_xyxy: np.ndarray) -> np.ndarray:
        """Boxes in network pixels -> original pixels, clipped to the original image."""
        out = np.array(boxes_xyxy, dtype=np.float64, copy=True).reshape(-1, 4)
        out[:, [0, 2]] = (out[:, [0, 2]] - self.pad_x) / self.scale
        out[:, [1, 3]] = (out[:, [1, 3]] - self.pad_y) / self.scale
        out[:, [0, 2]] = out[:, [0, 2]].clip(0, self.width)
        out[:, [1, 3]] = out[:, [1, 3]].clip(0, self.height)
        return out


def letterbox(image: np.ndarray, size: tuple[int, int], center: bool = True
              ) -> tuple[np.ndarray, Letterbox]:
    """Resize ``image`` (HxWxC) into ``size`` = (height, width) without distortion.

    ``center`` pads both sides equally (Ultralytics); otherwise the image sits top-left and the
    padding is right/bottom (YOLOX's ``preproc``).
    """
    net_h, net_w = size
    h, w = image.shape[:2]
    scale = min(net_h / h, net_w / w)
    new_w, new_h = max(1, int(round(w * scale))), max(1, int(round(h * scale)))
    resized = cv2.resize(image, (new_w, new_h),
                         interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    out = np.full((net_h, net_w, image.shape[2]), PAD_VALUE, dtype=image.dtype)
    if center:
        pad_x, pad_y = (net_w - new_w) // 2, (net_h - new_h) // 2
    else:
        pad_x = pad_y = 0
    out[pad_y:pad_y + new_h, pad_x:pad_x + new_w] = resized
    return out, Letterbox(scale=scale, pad_x=float(pad_x), pad_y=float(pad_y), width=w, height=h)
