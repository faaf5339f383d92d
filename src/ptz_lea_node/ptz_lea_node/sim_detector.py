"""The ``sim`` backend: the simulator's modelled detections (its confidence model stands in for
a network); the frame carries them, the image is optional."""
from __future__ import annotations

from ptz_common.detection import Detection

from .detector import Detector, DetectorError, Frame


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
