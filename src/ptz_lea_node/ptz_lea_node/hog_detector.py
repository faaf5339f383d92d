"""HOG backend: OpenCV's built-in Dalal-Triggs people detector (no weights to download)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ptz_common.detection import Detection, from_xyxy

from .detector import Detector, DetectorError, Frame, check_image
from .nms import nms


@dataclass(frozen=True)
class HogDetectorConfig:
    hit_threshold: float = 0.0     # SVM margin a window needs to count
    win_stride: int = 8            # px between detection windows (multiple of the 8 px cell)
    scale: float = 1.05            # image pyramid step
    score_scale: float = 1.0       # confidence = sigmoid(svm weight / score_scale)
    score_threshold: float = 0.25  # drop boxes below this confidence
    nms_iou: float = 0.45          # merge overlapping windows
    max_width: int = 960           # px: larger images are downscaled first (HOG cost ~ pixels)


class HogDetector(Detector):
    name = 'hog'
    needs_image = True

    def __init__(self, cfg: HogDetectorConfig = HogDetectorConfig()):
        if cfg.win_stride <= 0 or cfg.win_stride % 8:
            raise DetectorError(f'hog win_stride must be a positive multiple of 8, got {cfg.win_stride}')
        if not cfg.scale > 1.0:
            raise DetectorError(f'hog scale must be > 1, got {cfg.scale}')
        if not cfg.score_scale > 0:
            raise DetectorError(f'hog score_scale must be > 0, got {cfg.score_scale}')
        if cfg.max_width < 64:
            raise DetectorError(f'hog max_width must be >= 64, got {cfg.max_width}')
        self.cfg = cfg
        self.hog = cv2.HOGDescriptor()
        self.hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())

    def detect(self, frame: Frame) -> list[Detection]:
        image = check_image(frame, 'hog')
        h, w = image.shape[:2]
        if h < 128 or w < 64:
            raise DetectorError(f'hog detector needs an image of at least 64x128, got {w}x{h}')
        factor = min(1.0, self.cfg.max_width / w)
        small = image if factor == 1.0 else cv2.resize(
            image, (int(w * factor), int(h * factor)), interpolation=cv2.INTER_AREA)
        s = self.cfg.win_stride
        rects, weights = self.hog.detectMultiScale(
            small, hitThreshold=self.cfg.hit_threshold, winStride=(s, s), padding=(8, 8),
            scale=self.cfg.scale)
        if len(rects) == 0:
            return []
        rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4) / factor
        boxes = np.column_stack([rects[:, 0], rects[:, 1], rects[:, 0] + rects[:, 2],
                                 rects[:, 1] + rects[:, 3]])
        scores = np.array([1.0 / (1.0 + math.exp(-float(v) / self.cfg.score_scale))
                           for v in np.asarray(weights).reshape(-1)])
        out = []
        for i in nms(boxes, scores, self.cfg.nms_iou):
            if scores[i] >= self.cfg.score_threshold:
                out.append(from_xyxy('person', float(scores[i]), boxes[i], w, h))
        return out
