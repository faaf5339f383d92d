"""What every detector backend is: ``Detector.detect(frame) -> list[Detection]``.

The backends (``sim_detector``, ``onnx_detector``, ``hog_detector``) build on this base module;
``detectors`` picks one from a ``DetectorConfig``. Detections are ``ptz_common.detection``'s, the
record the policy, the comparator and the planner all work on.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from ptz_common.detection import Detection, DetectionError


class DetectorError(DetectionError):
    """Bad detector configuration or input: the message names what is wrong. A DetectionError,
    so callers that handle bad detections also handle a backend that produces them."""


@dataclass
class Frame:
    """What a backend may look at: the image (HxWx3 uint8, BGR) and/or the sim's detections."""
    width: int
    height: int
    image: np.ndarray | None = None
    sim_detections: list[Detection] | None = None
    stamp: float = 0.0


class Detector(abc.ABC):
    name = 'base'
    needs_image = True

    @abc.abstractmethod
    def detect(self, frame: Frame) -> list[Detection]:
        ...


def check_image(frame: Frame, backend: str) -> np.ndarray:
    """The frame's image as HxWx3 uint8, or a DetectorError saying why not."""
    img = frame.image
    if img is None:
        raise DetectorError(f'{backend} detector needs an image, the frame has none')
    if not isinstance(img, np.ndarray) or img.ndim != 3 or img.shape[2] != 3:
        shape = getattr(img, 'shape', type(img).__name__)
        raise DetectorError(f'{backend} detector needs an HxWx3 image, got shape {shape}')
    if img.dtype != np.uint8:
        raise DetectorError(f'{backend} detector needs a uint8 image, got {img.dtype}')
    if img.shape[0] < 8 or img.shape[1] < 8:
        raise DetectorError(f'{backend} detector: image {img.shape[1]}x{img.shape[0]} is too small')
    return img
