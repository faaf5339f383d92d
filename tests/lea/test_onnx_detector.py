"""The ONNX backend on tiny graphs built here: letterbox, YOLOv8 / YOLOX decoding, NMS, the
mapping back to original pixels, and clear errors for bad weights and sizes."""
import numpy as np
import pytest

from lea.tiny_onnx import gated_model, yolov8_const

from ptz_lea_node.detector import DetectorError, Frame
from ptz_lea_node.detectors import DetectorConfig, make_detector
from ptz_lea_node.letterbox import letterbox
from ptz_lea_node.nms import batched_nms, nms
from ptz_lea_node.onnx_detector import OnnxDetector, OnnxDetectorConfig
from ptz_lea_node.yolo_decode import decode, yolox_grids


def white(h, w):
    return np.full((h, w, 3), 255, np.uint8)


def test_letterbox_round_trip_center_and_corner():
    img = np.zeros((90, 160, 3), np.uint8)
    boxed, lb = letterbox(img, (64, 96), center=True)
    assert boxed.shape == (64, 96, 3)
    assert lb.scale == pytest.approx(0.6)
    assert lb.pad_x == 0 and lb.pad_y == (64 - 54) // 2
    # A box in original px maps to network px and back.
    orig = np.array([[10.0, 20.0, 50.0, 80.0]])
    net = orig * lb.scale + [lb.pad_x, lb.pad_y, lb.pad_x, lb.pad_y]
    assert np.allclose(lb.to_original(net), orig)
    _, lb2 = letterbox(img, (64, 96), center=False)
    assert lb2.pad_x == 0 and lb2.pad_y == 0


def test_nms_per_class():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [0, 0, 10, 10], [50, 50, 60, 60]], float)
    scores = np.array([0.9, 0.8, 0.7, 0.6])
    assert list(nms(boxes, scores, 0.5)) == [0, 3]
    assert sorted(batched_nms(boxes, scores, np.array([0, 0, 1, 0]), 0.5)) == [0, 2, 3]
    assert len(batched_nms(np.zeros((0, 4)), np.zeros(0), np.zeros(0), 0.5)) == 0


def test_yolov8_decode_both_layouts():
    const = yolov8_const()
    for arr in (const, const.transpose(0, 2, 1)):
        boxes, scores, cls = decode([arr], 'yolov8', 3, (64, 96), 0.25)
        assert len(boxes) == 3
        assert np.allclose(boxes[0], [38, 17, 58, 47])
        assert list(cls) == [0, 0, 2]
    with pytest.raises(DetectorError, match='4 \\+ 5 classes'):
        decode([const], 'yolov8', 5, (64, 96), 0.25)


def test_yolov8_model_end_to_end(tmp_path):
    path = gated_model(tmp_path / 'v8.onnx', yolov8_const(), slice(4, None), 1)
    det = OnnxDetector(OnnxDetectorConfig(weights=path, model_format='yolov8', input_size=(64, 96),
                                          class_names=('person', 'dog', 'car'), keep_classes=()))
    # 192x128 original -> scale 0.5, 96x64: no padding; boxes double in size.
    dets = det.detect(Frame(width=192, height=128, image=white(128, 192)))
    assert [d.class_name for d in dets] == ['person', 'vehicle']  # car maps to vehicle
    assert dets[0].cx == pytest.approx(96) and dets[0].cy == pytest.approx(64)
    assert dets[0].width == pytest.approx(40) and dets[0].height == pytest.approx(60)
    assert dets[0].confidence == pytest.approx(0.9, abs=1e-5)
    assert dets[0].image_width == 192 and not dets[0].truncated
    # The scores depend on the picture: a black frame detects nothing.
    assert det.detect(Frame(width=192, height=128, image=np.zeros((128, 192, 3), np.uint8))) == []


def test_yolox_raw_model_with_grid_decode(tmp_path):
    size = (64, 64)
    grids, strides = yolox_grids(size)
    assert grids.shape == (8 * 8 + 4 * 4 + 2 * 2, 2)
    const = np.zeros((1, grids.shape[0], 5 + 2), np.float32)
    # Stride-8 cell (x=3, y=2) is row 2 * 8 + 3; centre (3.5, 2.5) cells, size 16 px.
    row = 2 * 8 + 3
    const[0, row, :4] = (0.5, 0.5, np.log(2.0), np.log(2.0))
    const[0, row, 4] = 0.9
    const[0, row, 5 + 1] = 1.0
    path = gated_model(tmp_path / 'yolox.onnx', const, slice(4, 5), 2, size=size,
                       gate_scale=1 / 255)
    det = OnnxDetector(OnnxDetectorConfig(weights=path, model_format='yolox_raw', input_size=size,
                                          class_names=('bicycle', 'person'), score_threshold=0.3))
    # 128x96 original: scale 0.5, image top-left (YOLOX pads right/bottom).
    dets = det.detect(Frame(width=128, height=96, image=white(96, 128)))
    assert len(dets) == 1 and dets[0].class_name == 'person'
    assert (dets[0].cx, dets[0].cy) == pytest.approx((56.0, 40.0))
    assert (dets[0].width, dets[0].height) == pytest.approx((32.0, 32.0))
    # YOLOX takes unnormalised BGR 0..255 and pads with grey 114: the top 48 rows are white,
    # the bottom 16 padding, so the gate is (255 * 48 + 114 * 16) / 64 / 255.
    gate = (255 * 48 + 114 * 16) / 64 / 255
    assert dets[0].confidence == pytest.approx(0.9 * gate, abs=1e-4)


def test_errors_name_the_problem(tmp_path):
    with pytest.raises(DetectorError, match='no weights'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=''))
    with pytest.raises(DetectorError, match='does not exist'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=str(tmp_path / 'missing.onnx')))
    with pytest.raises(DetectorError, match='is not a file'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=str(tmp_path)))
    junk = tmp_path / 'junk.onnx'
    junk.write_bytes(b'not a model')
    with pytest.raises(DetectorError, match='cannot load'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=str(junk)))
    path = gated_model(tmp_path / 'v8.onnx', yolov8_const(), slice(4, None), 1)
    with pytest.raises(DetectorError, match='expects input 64x96 .* input_size is 640x640'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=path))
    with pytest.raises(DetectorError, match='multiples of 32'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=path, onnx_input_size=(50, 96)))
    with pytest.raises(DetectorError, match='format'):
        make_detector(DetectorConfig(backend='onnx', onnx_weights=path, onnx_format='ssd',
                                     onnx_input_size=(64, 96)))
    det = make_detector(DetectorConfig(backend='onnx', onnx_weights=path, onnx_input_size=(64, 96),
                                       class_names=('a', 'b', 'c')))
    with pytest.raises(DetectorError, match='HxWx3'):
        det.detect(Frame(width=10, height=10, image=np.zeros((10, 10), np.uint8)))
    with pytest.raises(DetectorError, match='uint8'):
        det.detect(Frame(width=10, height=10, image=np.zeros((10, 10, 3), np.float32)))
    with pytest.raises(DetectorError, match='needs an image'):
        det.detect(Frame(width=10, height=10))
    # The COCO-80 default does not fit this 3-class model's output.
    coco = make_detector(DetectorConfig(backend='onnx', onnx_weights=path, onnx_input_size=(64, 96)))
    with pytest.raises(DetectorError, match='check class_names'):
        coco.detect(Frame(width=96, height=64, image=white(64, 96)))
    with pytest.raises(DetectorError, match='unknown detector backend'):
        make_detector(DetectorConfig(backend='yolo'))
