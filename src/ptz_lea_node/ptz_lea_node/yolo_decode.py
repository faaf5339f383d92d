"""Decoding of YOLOv8- and YOLOX-style ONNX outputs into boxes, scores and class indices.

Formats (all boxes in network-input pixels):
- ``yolov8``: one output (1, 4 + C, N) (Ultralytics export) or its transpose (1, N, 4 + C);
  rows cx, cy, w, h, then C class scores already passed through a sigmoid.
- ``yolox``: one output (1, N, 5 + C) decoded in the graph (``decode_in_inference``): cx, cy, w,
  h, objectness, C class scores; score = objectness * class score.
- ``yolox_raw``: the same layout straight from the head (YOLOX's default ONNX export): x, y are
  offsets in grid cells and w, h log sizes, over the strides 8, 16, 32; decoded here as YOLOX's
  ``demo_postprocess`` does.
"""
from __future__ import annotations

import numpy as np

from .detector import DetectorError

FORMATS = ('yolov8', 'yolox', 'yolox_raw')
YOLOX_STRIDES = (8, 16, 32)


def yolox_grids(input_size: tuple[int, int], strides=YOLOX_STRIDES) -> tuple[np.ndarray, np.ndarray]:
    """Grid cell origins (N, 2) and their strides (N, 1), in YOLOX's output order."""
    grids, expanded = [], []
    h, w = input_size
    for s in strides:
        gh, gw = h // s, w // s
        xv, yv = np.meshgrid(np.arange(gw), np.arange(gh))
        grids.append(np.stack((xv, yv), 2).reshape(-1, 2))
        expanded.append(np.full((gh * gw, 1), s))
    return np.concatenate(grids).astype(np.float64), np.concatenate(expanded).astype(np.float64)


def _single_output(outputs: list[np.ndarray]) -> np.ndarray:
    if len(outputs) != 1:
        raise DetectorError(f'expected one model output, got {len(outputs)}')
    out = np.asarray(outputs[0], dtype=np.float64)
    if out.ndim == 3:
        if out.shape[0] != 1:
            raise DetectorError(f'expected batch size 1 in the model output, got shape {out.shape}')
        out = out[0]
    if out.ndim != 2:
        raise DetectorError(f'model output must be (1, rows, cols), got shape {np.shape(outputs[0])}')
    return out


def decode(outputs: list[np.ndarray], model_format: str, num_classes: int,
           input_size: tuple[int, int], score_threshold: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(boxes xyxy (K, 4), scores (K,), class indices (K,)) above ``score_threshold``."""
    if model_format not in FORMATS:
        raise DetectorError(f'unknown ONNX model format {model_format!r}; expected one of {FORMATS}')
    out = _single_output(outputs)
    if model_format == 'yolov8':
        channels = 4 + num_classes
        if out.shape[0] == channels and out.shape[1] != channels:
            out = out.T
        elif out.shape[1] != channels:
            raise DetectorError(f'yolov8 output {out.shape} has no axis of 4 + {num_classes} '
                                f'classes = {channels}; check class_names')
        xywh, cls = out[:, :4], out[:, 4:]
        cls_idx = cls.argmax(1)
        scores = cls[np.arange(len(cls)), cls_idx]
    else:
        channels = 5 + num_classes
        if out.shape[1] != channels:
            raise DetectorError(f'{model_format} output {out.shape} needs {channels} columns '
                                f'(5 + {num_classes} classes); check class_names')
        xywh = out[:, :4].copy()
        if model_format == 'yolox_raw':
            grids, strides = yolox_grids(input_size)
            if grids.shape[0] != out.shape[0]:
                raise DetectorError(
                    f'yolox_raw output has {out.shape[0]} rows but a {input_size[1]}x{input_size[0]} '
                    f'input gives {grids.shape[0]} grid cells over strides {YOLOX_STRIDES}')
            xywh[:, :2] = (xywh[:, :2] + grids) * strides
            xywh[:, 2:4] = np.exp(np.clip(xywh[:, 2:4], -20, 20)) * strides
        cls = out[:, 5:]
        cls_idx = cls.argmax(1)
        scores = out[:, 4] * cls[np.arange(len(cls)), cls_idx]
    keep = scores >= score_threshold
    xywh, scores, cls_idx = xywh[keep], scores[keep], cls_idx[keep]
    boxes = np.empty_like(xywh)
    boxes[:, 0] = xywh[:, 0] - xywh[:, 2] / 2
    boxes[:, 1] = xywh[:, 1] - xywh[:, 3] / 2
    boxes[:, 2] = xywh[:, 0] + xywh[:, 2] / 2
    boxes[:, 3] = xywh[:, 1] + xywh[:, 3] / 2
    return boxes, scores, cls_idx
