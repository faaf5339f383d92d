"""The HOG people detector finds a drawn silhouette and nothing on a blank frame; the sim
backend passes the simulator's detections through; bad input gets clear errors."""
import cv2
import numpy as np
import pytest

from ptz_common.detection import Detection, DetectionError

from ptz_lea_node.detector import DetectorError, Frame
from ptz_lea_node.detectors import DetectorConfig, make_detector
from ptz_lea_node.sim_detector import SimDetector


def draw_person(img, x, y, s, col=(40, 40, 40)):
    def p(dx, dy):
        return (x + int(dx * s), y + int(dy * s))
    cv2.circle(img, p(0, 10), int(9 * s), col, -1)
    cv2.rectangle(img, p(-12, 20), p(12, 60), col, -1)
    cv2.line(img, p(-12, 22), p(-18, 58), col, int(6 * s))
    cv2.line(img, p(12, 22), p(18, 58), col, int(6 * s))
    cv2.line(img, p(-6, 60), p(-9, 100), col, int(8 * s))
    cv2.line(img, p(6, 60), p(9, 100), col, int(8 * s))


def test_hog_finds_a_silhouette():
    img = np.full((360, 640, 3), 200, np.uint8)
    draw_person(img, 320, 100, 1.6)  # spans y 100..260 around x 320
    det = make_detector(DetectorConfig(backend='hog', score_threshold=0.5))
    dets = det.detect(Frame(width=640, height=360, image=img))
    assert len(dets) >= 1
    best = max(dets, key=lambda d: d.confidence)
    assert best.class_name == 'person'
    assert abs(best.cx - 320) < 30 and 100 < best.cy < 260
    assert best.height > 100
    blank = np.full((360, 640, 3), 200, np.uint8)
    assert det.detect(Frame(width=640, height=360, image=blank)) == []


def test_hog_errors():
    det = make_detector(DetectorConfig(backend='hog'))
    with pytest.raises(DetectorError, match='at least 64x128'):
        det.detect(Frame(width=60, height=60, image=np.zeros((60, 60, 3), np.uint8)))
    with pytest.raises(DetectorError, match='win_stride'):
        make_detector(DetectorConfig(backend='hog', hog_win_stride=5))
    with pytest.raises(DetectorError, match='scale must be > 1'):
        make_detector(DetectorConfig(backend='hog', hog_scale=1.0))
    with pytest.raises(DetectorError, match="unknown detector backend 'yolo9000'"):
        make_detector(DetectorConfig(backend='yolo9000'))


def sim_det(conf, w=640, h=360):
    return Detection(class_name='person', confidence=conf, cx=100, cy=100, width=10, height=30,
                     image_width=w, image_height=h, truth_id=3)


def test_sim_backend_passes_detections_through():
    det = SimDetector(score_threshold=0.2)
    assert not det.needs_image
    out = det.detect(Frame(width=640, height=360, sim_detections=[sim_det(0.5), sim_det(0.1)]))
    assert [d.confidence for d in out] == [0.5]
    assert out[0].truth_id == 3
    with pytest.raises(DetectorError, match='no simulator detections'):
        det.detect(Frame(width=640, height=360))
    with pytest.raises(DetectorError, match='refers to a 320x180 image'):
        det.detect(Frame(width=640, height=360, sim_detections=[sim_det(0.5, 320, 180)]))
    with pytest.raises(DetectorError, match='score_threshold'):
        SimDetector(score_threshold=1.5)


def test_detection_rejects_nonsense():
    # Detector errors are detection errors: a caller handling one handles both.
    assert issubclass(DetectorError, DetectionError)
    with pytest.raises(DetectionError, match='not finite'):
        Detection(class_name='person', confidence=float('nan'), cx=0, cy=0, width=1, height=1,
                  image_width=10, image_height=10)
    with pytest.raises(DetectionError, match='image size'):
        Detection(class_name='person', confidence=0.5, cx=0, cy=0, width=1, height=1,
                  image_width=0, image_height=10)
    d = sim_det(0.5)
    assert d.x_offset == pytest.approx((100 - 320) / 640)
    assert d.area_ratio == pytest.approx(300 / (640 * 360))
