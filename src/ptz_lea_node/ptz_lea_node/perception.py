"""What the LEA makes of one frame before deciding: world rays from the head state at the
frame, appearance features from the image. lea_node and evaluation both call ``annotate``, so
the executor sees the same detections in both."""
from __future__ import annotations

import numpy as np
from ptz_common.detection import Detection, annotate_rays
from ptz_common.head import HeadState

from .features import FeatureExtractor


def annotate(head: HeadState, detections: list[Detection], image: np.ndarray | None = None,
             features: FeatureExtractor | None = None) -> list[Detection]:
    """``detections`` with the bearing, elevation and foot point of their box (``head``: the
    state at the frame), and with appearance features of their crops when an image (HxWx3 BGR)
    and an extractor are given."""
    dets = annotate_rays(head, detections)
    if image is not None and features is not None and dets:
        dets = features.annotate(image, dets)
    return dets
