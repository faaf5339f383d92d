"""Tiny ONNX detector graphs built in the tests (no downloads): constant YOLO-style predictions
whose scores scale with the mean brightness of the input, so the pre-processing really feeds them."""
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper


def gated_model(path, const: np.ndarray, gate_cols: slice, channel_axis: int, size=(64, 96),
                gate_scale: float = 1.0) -> str:
    """A graph whose output is ``const`` with the score columns multiplied by the mean of the
    input image, so a black frame yields no detections and the input really flows through."""
    inp = helper.make_tensor_value_info('images', TensorProto.FLOAT, [1, 3, *size])
    out = helper.make_tensor_value_info('output', TensorProto.FLOAT, list(const.shape))
    mask = np.zeros_like(const, dtype=np.float32)
    idx = [slice(None)] * const.ndim
    idx[channel_axis] = gate_cols
    mask[tuple(idx)] = 1.0
    nodes = [
        helper.make_node('ReduceMean', ['images'], ['m0'], axes=[1, 2, 3], keepdims=0),
        helper.make_node('Mul', ['m0', 'gate_scale'], ['m']),
        # factor = 1 - mask + mask * m: box columns stay, score columns scale with the mean.
        helper.make_node('Mul', ['mask', 'm'], ['mm']),
        helper.make_node('Sub', ['one', 'mask'], ['inv']),
        helper.make_node('Add', ['inv', 'mm'], ['factor']),
        helper.make_node('Mul', ['const', 'factor'], ['output']),
    ]
    inits = [numpy_helper.from_array(const.astype(np.float32), 'const'),
             numpy_helper.from_array(mask, 'mask'),
             numpy_helper.from_array(np.ones_like(mask), 'one'),
             numpy_helper.from_array(np.array([gate_scale], np.float32), 'gate_scale')]
    graph = helper.make_graph(nodes, 'tiny', [inp], [out], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid('', 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return str(path)


def yolov8_const(n=6, classes=3):
    """(1, 4 + C, N): two overlapping class-0 boxes, one class-2 box on top of them, rest empty."""
    out = np.zeros((1, 4 + classes, n), np.float32)
    rows = [  # cx, cy, w, h in network px (input 64x96), class, score
        (48, 32, 20, 30, 0, 0.9),
        (49, 33, 20, 30, 0, 0.8),   # IoU ~0.85 with the first: suppressed
        (48, 32, 20, 30, 2, 0.7),   # same place, other class: kept
        (10, 10, 6, 6, 1, 0.1),     # under threshold
    ]
    for j, (cx, cy, w, h, c, s) in enumerate(rows):
        out[0, :4, j] = (cx, cy, w, h)
        out[0, 4 + c, j] = s
    return out


