"""The map layers as visualization_msgs/MarkerArray, and images in and out of sensor_msgs.

One MarkerArray per update, led by a DELETEALL so that markers of a camera or target that is
gone do not linger in RViz. Namespaces: ``fov`` (a filled wedge per camera, TRIANGLE_LIST,
plus its outline, LINE_STRIP), ``cameras`` (a cube per mount), ``targets`` (a cylinder per
truth target: green enhanced, orange not), ``fused`` (a flat ring per planner target),
``assignments`` (a line per camera), ``labels`` (text). All in ``frame_id`` (world), z up.
"""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from sensor_msgs.msg import Image
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ptz_lea_node.ros.messages import image_from_msg
from ptz_sim_node.ros.convert import image_to_msg

from ..map_layers import MapLayers

WEDGE_ALPHA = 0.25
LIFETIME = Duration(sec=0)        # 0: until replaced (the DELETEALL of the next update)


def _colour(rgb, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=rgb[0] / 255.0, g=rgb[1] / 255.0, b=rgb[2] / 255.0, a=float(a))


def _marker(ns: str, mid: int, kind: int, stamp: Time, frame_id: str) -> Marker:
    m = Marker(ns=ns, id=mid, type=kind, action=Marker.ADD, lifetime=LIFETIME)
    m.header.stamp, m.header.frame_id = stamp, frame_id
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = 1.0
    return m


def markers_msg(lay: MapLayers, stamp: Time, frame_id: str = 'world', z: float = 0.05) -> MarkerArray:
    out = [Marker(action=Marker.DELETEALL)]
    out[0].header.stamp, out[0].header.frame_id = stamp, frame_id
    for k, w in enumerate(lay.wedges):
        fill = _marker('fov', k, Marker.TRIANGLE_LIST, stamp, frame_id)
        apex = w.points[0]
        for a, b in zip(w.points[1:-1], w.points[2:]):
            fill.points += [Point(x=apex[0], y=apex[1], z=z), Point(x=a[0], y=a[1], z=z),
                            Point(x=b[0], y=b[1], z=z)]
        fill.color = _colour(w.colour, WEDGE_ALPHA)
        edge = _marker('fov', 1000 + k, Marker.LINE_STRIP, stamp, frame_id)
        edge.scale.x = 0.5
        edge.points = [Point(x=p[0], y=p[1], z=z) for p in (*w.points, w.points[0])]
        edge.color = _colour(w.colour)
        out += [fill, edge]
    for k, (cid, (x, y)) in enumerate(lay.cameras):
        cube = _marker('cameras', k, Marker.CUBE, stamp, frame_id)
        cube.pose.position = Point(x=x, y=y, z=3.0)
        cube.scale.x = cube.scale.y = 3.0
        cube.scale.z = 6.0
        cube.color = _colour((60, 140, 255))
        text = _marker('labels', k, Marker.TEXT_VIEW_FACING, stamp, frame_id)
        text.pose.position = Point(x=x, y=y, z=9.0)
        text.scale.z = 4.0
        text.text = cid
        text.color = _colour((255, 255, 255))
        out += [cube, text]
    for k, d in enumerate(lay.dots):
        if d.kind == 'truth':
            m = _marker('targets', k, Marker.CYLINDER, stamp, frame_id)
            m.pose.position = Point(x=d.position[0], y=d.position[1], z=1.0)
            m.scale.x = m.scale.y = 3.0
            m.scale.z = 2.0
        else:
            m = _marker('fused', k, Marker.CYLINDER, stamp, frame_id)
            m.pose.position = Point(x=d.position[0], y=d.position[1], z=0.1)
            m.scale.x = m.scale.y = 6.0
            m.scale.z = 0.2
        m.color = _colour(d.colour, 1.0 if d.kind == 'truth' else 0.5)
        text = _marker('labels', 100 + k, Marker.TEXT_VIEW_FACING, stamp, frame_id)
        text.pose.position = Point(x=d.position[0], y=d.position[1], z=5.0 if d.kind == 'truth' else 8.0)
        text.scale.z = 3.0
        text.text = d.label
        text.color = _colour((255, 255, 255))
        out += [m, text]
    for k, ln in enumerate(lay.lines):
        m = _marker('assignments', k, Marker.LINE_LIST, stamp, frame_id)
        m.scale.x = 0.8
        m.points = [Point(x=ln.start[0], y=ln.start[1], z=z + 0.5), Point(x=ln.end[0], y=ln.end[1], z=z + 0.5)]
        m.color = _colour(ln.colour)
        out.append(m)
    return MarkerArray(markers=out)


def rgb_from_msg(msg: Image) -> np.ndarray:
    """An Image (rgb8, bgr8, mono8, rgba8, bgra8) as an HxWx3 uint8 RGB array."""
    return np.ascontiguousarray(image_from_msg(msg)[:, :, ::-1])


def mosaic_msg(rgb: np.ndarray, stamp: Time, frame_id: str = 'world') -> Image:
    return image_to_msg(np.ascontiguousarray(rgb), frame_id, stamp)
