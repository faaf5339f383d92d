"""ONNX detector backend: a YOLOX / YOLOv8-style model run with onnxruntime on the CPU.

Pre-processing is our own letterbox (``letterbox``), decoding is ``yolo_decode`` and
suppression ``nms``; only the network itself runs in onnxruntime.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from ptz_common.detection import Detection, from_xyxy

from .detector import Detector, DetectorError, Frame, check_image
from .letterbox import letterbox
from .nms import batched_nms
from .yolo_decode import FORMATS, decode

COCO80 = (
    'person', 'bicycle', 'car', 'motorcycle', 'airplane', 'bus', 'train', 'truck', 'boat',
    'traffic light', 'fire hydrant', 'stop sign', 'parking meter', 'bench', 'bird', 'cat', 'dog',
    'horse', 'sheep', 'cow', 'elephant', 'bear', 'zebra', 'giraffe', 'backpack', 'umbrella',
    'handbag', 'tie', 'suitcase', 'frisbee', 'skis', 'snowboard', 'sports ball', 'kite',
    'baseball bat', 'baseball glove', 'skateboard', 'surfboard', 'tennis racket', 'bottle',
    'wine glass', 'cup', 'fork', 'knife', 'spoon', 'bowl', 'banana', 'apple', 'sandwich', 'orange',
    'broccoli', 'carrot', 'hot dog', 'pizza', 'donut', 'cake', 'chair', 'couch', 'potted plant',
    'bed', 'dining table', 'toilet', 'tv', 'laptop', 'mouse', 'remote', 'keyboard', 'cell phone',
    'microwave', 'oven', 'toaster', 'sink', 'refrigerator', 'book', 'clock', 'vase', 'scissors',
    'teddy bear', 'hair drier', 'toothbrush')

# The project speaks of persons and vehicles; COCO's road vehicles all count as "vehicle".
PROJECT_CLASS = {'car': 'vehicle', 'truck': 'vehicle', 'bus': 'vehicle', 'motorcycle': 'vehicle'}


@dataclass(frozen=True)
class OnnxDetectorConfig:
    weights: str                          # path to the .onnx file
    model_format: str = 'yolov8'          # yolov8 | yolox | yolox_raw
    input_size: tuple[int, int] = (640, 640)  # (height, width) the model was exported with
    score_threshold: float = 0.25         # drop boxes scoring below this
    nms_iou: float = 0.45                 # IoU above which the lower-scored box of a class goes
    class_names: tuple[str, ...] = ()     # model's class list; empty: COCO-80
    keep_classes: tuple[str, ...] = ('person', 'vehicle')  # after PROJECT_CLASS; empty: all
    max_detections: int = 100             # after NMS
    threads: int = 1                      # onnxruntime intra-op threads


class OnnxDetector(Detector):
    name = 'onnx'
    needs_image = True

    def __init__(self, cfg: OnnxDetectorConfig):
        if cfg.model_format not in FORMATS:
            raise DetectorError(f'onnx model_format {cfg.model_format!r} is not one of {FORMATS}')
        if len(cfg.input_size) != 2 or min(cfg.input_size) < 32 or any(
                s % 32 for s in cfg.input_size):
            raise DetectorError(f'onnx input_size must be (height, width), multiples of 32, '
                                f'got {tuple(cfg.input_size)}')
        if not 0.0 <= cfg.score_threshold < 1.0 or not 0.0 < cfg.nms_iou <= 1.0:
            raise DetectorError(f'onnx score_threshold must be in [0, 1) and nms_iou in (0, 1], '
                                f'got {cfg.score_threshold} and {cfg.nms_iou}')
        if not cfg.weights:
            raise DetectorError('onnx detector: no weights given (parameter onnx_weights)')
        if not os.path.exists(cfg.weights):
            raise DetectorError(f'onnx detector: weights file {cfg.weights!r} does not exist')
        if not os.path.isfile(cfg.weights):
            raise DetectorError(f'onnx detector: weights path {cfg.weights!r} is not a file')
        import onnxruntime as ort
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = cfg.threads
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        try:
            self.session = ort.InferenceSession(cfg.weights, sess_options=opts,
                                                providers=['CPUExecutionProvider'])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise DetectorError(f'onnx detector: cannot load {cfg.weights!r} as an ONNX model: '
                                f'{str(exc).strip()[:300]}') from None
        inputs = self.session.get_inputs()
        if len(inputs) != 1:
            raise DetectorError(f'onnx detector: the model has {len(inputs)} inputs, expected one image')
        self.input_name = inputs[0].name
        shape = inputs[0].shape
        if len(shape) != 4 or (isinstance(shape[1], int) and shape[1] != 3):
            raise DetectorError(f'onnx detector: model input {self.input_name!r} has shape {shape}, '
                                f'expected (1, 3, H, W)')
        fixed = tuple(s for s in shape[2:])
        if all(isinstance(s, int) for s in fixed) and tuple(fixed) != tuple(cfg.input_size):
            raise DetectorError(f'onnx detector: model {cfg.weights!r} expects input '
                                f'{fixed[0]}x{fixed[1]} (HxW) but input_size is '
                                f'{cfg.input_size[0]}x{cfg.input_size[1]}')
        self.cfg = cfg
        self.class_names = tuple(cfg.class_names) or COCO80

    def preprocess(self, image: np.ndarray):
        """BGR uint8 image -> (NCHW float32 tensor, Letterbox)."""
        yolox = self.cfg.model_format != 'yolov8'
        boxed, lb = letterbox(image, self.cfg.input_size, center=not yolox)
        if yolox:
            # YOLOX (>= 0.2) takes BGR in 0..255, unnormalised.
            tensor = boxed.astype(np.float32)
        else:
            # Ultralytics takes RGB scaled to 0..1.
            tensor = boxed[:, :, ::-1].astype(np.float32) / 255.0
        return np.ascontiguousarray(tensor.transpose(2, 0, 1)[None]), lb

    def detect(self, frame: Frame) -> list[Detection]:
        image = check_image(frame, 'onnx')
        tensor, lb = self.preprocess(image)
        try:
            outputs = self.session.run(None, {self.input_name: tensor})
        except Exception as exc:
            raise DetectorError(f'onnx detector: inference failed: {str(exc).strip()[:300]}') from None
        boxes, scores, cls = decode(outputs, self.cfg.model_format, len(self.class_names),
                                    self.cfg.input_size, self.cfg.score_threshold)
        keep = batched_nms(boxes, scores, cls, self.cfg.nms_iou)[:self.cfg.max_detections]
        boxes = lb.to_original(boxes[keep])
        h, w = image.shape[:2]
        out = []
        for box, score, c in zip(boxes, scores[keep], cls[keep]):
            raw = self.class_names[int(c)]
            name = PROJECT_CLASS.get(raw, raw)
            if self.cfg.keep_classes and name not in self.cfg.keep_classes:
                continue
            if box[2] - box[0] < 1 or box[3] - box[1] < 1:
                continue
            out.append(from_xyxy(name, float(score), box, w, h))
        return out
