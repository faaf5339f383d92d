"""Pick a detector backend by name: ``make_detector(DetectorConfig(backend=...))``.

- ``sim``: the simulator's modelled detections (``sim_detector``);
- ``onnx``: a YOLOX / YOLOv8-style ONNX model run with onnxruntime (``onnx_detector``);
- ``hog``: OpenCV's built-in HOG people detector (``hog_detector``), no download.

This module sits above the base (``detector``) and the backends, so the package reads
top-down. onnxruntime itself is imported only when an ONNX detector is built.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .detector import Detector, DetectorError
from .hog_detector import HogDetector, HogDetectorConfig
from .onnx_detector import OnnxDetector, OnnxDetectorConfig
from .sim_detector import SimDetector

BACKENDS = ('sim', 'onnx', 'hog')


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
        return OnnxDetector(OnnxDetectorConfig(
            weights=cfg.onnx_weights, model_format=cfg.onnx_format,
            input_size=tuple(cfg.onnx_input_size), score_threshold=cfg.score_threshold,
            nms_iou=cfg.nms_iou, class_names=tuple(cfg.class_names),
            keep_classes=tuple(cfg.keep_classes)))
    if cfg.backend == 'hog':
        return HogDetector(HogDetectorConfig(
            hit_threshold=cfg.hog_hit_threshold, win_stride=cfg.hog_win_stride,
            scale=cfg.hog_scale, score_scale=cfg.hog_score_scale,
            score_threshold=cfg.score_threshold))
    raise DetectorError(f'unknown detector backend {cfg.backend!r}; expected one of {BACKENDS}')
