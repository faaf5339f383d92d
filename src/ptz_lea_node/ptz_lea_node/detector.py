"""One interface for every detector backend: ``detect(frame) -> list[Detection]``.

Backends:
- ``sim``: the simulator's modelled detections (its confidence model stands in for a network);
  the frame carries them, the image is optional.
- ``onnx``: a YOLOX / YOLOv8-style ONNX model run with onnxruntime (``onnx_detector``).
- ``hog``: OpenCV's built-in HOG people detector (``hog_detector``), no download.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from .detection import Detection, DetectorError

BACKENDS = ('sim', 'onnx', 'hog')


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


class SimDetector(Detector):
    """Passes the simulator's detections through, dropping those under the score threshold."""
    name = 'sim'
    needs_image = False

    def __init__(self, score_threshold: float = 0.0):
        if not 0.0 <= score_threshold < 1.0:
            raise DetectorError(f'sim detector score_threshold must be in [0, 1), got {score_threshold}')
        self.score_threshold = score_threshold

    def detect(self, frame: Frame) -> list[Detection]:
        if frame.sim_detections is None:
            raise DetectorError('sim detector: the frame carries no simulator detections')
        out = []
        for det in frame.sim_detections:
            if det.image_width != frame.width or det.image_height != frame.height:
                raise DetectorError(
                    f'sim detection refers to a {det.image_width}x{det.image_height} image, '
                    f'the frame is {frame.width}x{frame.height}')
            if det.confidence >= self.score_threshold:
                out.append(det)
        return out


@dataclass(frozen=True)
class DetectorConfig:
    backend: str = 'sim'                 # sim | onnx | hog
    score_threshold: float = 0.25        # detections below this are dropped
    onnx_weights: str = ''               # path to the .onnx file (onnx backend)
    onnx_format: str = 'yolov8'          # yolov8 | yolox | yolox_raw (grid outputs, decoded here)
    onnx_input_size: tuple[int, int] = (640, 640)  # (height, width) the model expects
    nms_iou: float = 0.45                # IoU above which the lower-scored box is suppressed
    class_names: tuple[str, ...] = field(default=())   # empty: COCO-80
    keep_classes: tuple[str, ...] = ('person', 'vehicle')  # after mapping; empty keeps all
    hog_hit_threshold: float = 0.0       # SVM margin for the HOG detector
    hog_win_stride: int = 8              # px
    hog_scale: float = 1.05              # pyramid scale step
    hog_score_scale: float = 1.0         # confidence = sigmoid(weight / scale)


def make_detector(cfg: DetectorConfig) -> Detector:
    if cfg.backend == 'sim':
        return SimDetector(cfg.score_threshold)
    if cfg.backend == 'onnx':
        from .onnx_detector import OnnxDetector, OnnxDetectorConfig
        return OnnxDetector(OnnxDetectorConfig(
            weights=cfg.onnx_weights, model_format=cfg.onnx_format,
            input_size=tuple(cfg.onnx_input_size), score_threshold=cfg.score_threshold,
            nms_iou=cfg.nms_iou, class_names=tuple(cfg.class_names),
            keep_classes=tuple(cfg.keep_classes)))
    if cfg.backend == 'hog':
        from .hog_detector import HogDetector, HogDetectorConfig
        return HogDetector(HogDetectorConfig(
            hit_threshold=cfg.hog_hit_threshold, win_stride=cfg.hog_win_stride,
            scale=cfg.hog_scale, score_scale=cfg.hog_score_scale,
            score_threshold=cfg.score_threshold))
    raise DetectorError(f'unknown detector backend {cfg.backend!r}; expected one of {BACKENDS}')
