"""The top-down map of a moment: cameras, FOV wedges, targets, assignments. ROS-free.

World x to the right, y up (REP 103), one scale on both axes; a 50 m grid and a scale bar.
What is drawn is ``map_layers.layers(frame)``; occluders of the scenario (when given) are grey
shapes underneath. Truth targets are filled dots (green: enhanced by the success rule,
orange: not yet), the planner's fused targets rings, assignments magenta lines from the mount.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from .frames import EpisodeFrame
from .map_layers import CAMERA, layers

BACKGROUND = (236, 236, 228)
GRID = (214, 214, 204)
OCCLUDER = (150, 150, 150)
INK = (30, 30, 30)
FONT = cv2.FONT_HERSHEY_SIMPLEX
GRID_M = 50.0


class MapTransform:
    """World metres <-> map pixels for an extent (x0, y0, x1, y1) in an image of ``size``."""

    def __init__(self, extent, size: tuple[int, int], pad: int = 8):
        x0, y0, x1, y1 = extent
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f'map: empty extent {extent}')
        w, h = size
        self.scale = min((w - 2 * pad) / (x1 - x0), (h - 2 * pad) / (y1 - y0))   # px per m
        self.ox = pad + ((w - 2 * pad) - self.scale * (x1 - x0)) / 2 - self.scale * x0
        self.oy = pad + ((h - 2 * pad) - self.scale * (y1 - y0)) / 2 + self.scale * y1
        self.extent, self.size = extent, size

    def px(self, x: float, y: float) -> tuple[int, int]:
        return int(round(self.ox + self.scale * x)), int(round(self.oy - self.scale * y))

    def pts(self, points) -> np.ndarray:
        return np.array([self.px(x, y) for x, y in points], np.int32)


def _grid(img, tf: MapTransform):
    x0, y0, x1, y1 = tf.extent
    for gx in np.arange(math.floor(x0 / GRID_M) * GRID_M, x1 + GRID_M, GRID_M):
        cv2.line(img, tf.px(gx, y0 - GRID_M), tf.px(gx, y1 + GRID_M), GRID, 1)
    for gy in np.arange(math.floor(y0 / GRID_M) * GRID_M, y1 + GRID_M, GRID_M):
        cv2.line(img, tf.px(x0 - GRID_M, gy), tf.px(x1 + GRID_M, gy), GRID, 1)
    # Scale bar: 50 m, bottom left.
    h = img.shape[0]
    L = int(round(GRID_M * tf.scale))
    cv2.line(img, (10, h - 12), (10 + L, h - 12), INK, 2)
    cv2.putText(img, f'{GRID_M:.0f} m', (12, h - 18), FONT, 0.38, INK, 1, cv2.LINE_AA)


def _occluders(img, tf: MapTransform, scenario):
    for o in getattr(scenario, 'occluders', ()):
        if o.kind == 'building':
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            hl, hw = o.size[0] / 2, o.size[1] / 2
            corners = [(o.position[0] + a * hl * c - b * hw * s, o.position[1] + a * hl * s + b * hw * c)
                       for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
            cv2.fillPoly(img, [tf.pts(corners)], OCCLUDER)
        else:
            cv2.circle(img, tf.px(*o.position), max(2, int(round(o.radius * tf.scale))), OCCLUDER, -1)


def topdown(frame: EpisodeFrame, extent, size: tuple[int, int] = (420, 420), scenario=None,
            range_m: float = 150.0, caption: str = '') -> np.ndarray:
    """(h, w, 3) uint8 RGB map of ``frame`` over ``extent`` (``map_layers.extent``)."""
    w, h = int(size[0]), int(size[1])
    if w < 64 or h < 64:
        raise ValueError(f'topdown: size must be at least 64x64 px (got {size})')
    tf = MapTransform(extent, (w, h))
    img = np.full((h, w, 3), BACKGROUND, np.uint8)
    _grid(img, tf)
    if scenario is not None:
        _occluders(img, tf, scenario)
    lay = layers(frame, range_m)
    tint = img.copy()
    for wd in lay.wedges:
        cv2.fillPoly(tint, [tf.pts(wd.points)], wd.colour)
    img[:] = cv2.addWeighted(tint, 0.25, img, 0.75, 0)
    for wd in lay.wedges:
        cv2.polylines(img, [tf.pts(wd.points)], True, wd.colour, 1, cv2.LINE_AA)
    for ln in lay.lines:
        cv2.line(img, tf.px(*ln.start), tf.px(*ln.end), ln.colour, 2, cv2.LINE_8)
    r = 5
    for d in lay.dots:
        p = tf.px(*d.position)
        if d.kind == 'truth':
            cv2.circle(img, p, r, d.colour, -1, cv2.LINE_8)
            cv2.putText(img, d.label, (p[0] + r + 2, p[1] - r), FONT, 0.38, INK, 1, cv2.LINE_AA)
        else:
            cv2.circle(img, p, r + 3, d.colour, 1, cv2.LINE_AA)
            cv2.putText(img, d.label, (p[0] + r + 2, p[1] + r + 10), FONT, 0.34, (90, 90, 90), 1, cv2.LINE_AA)
    for cid, (x, y) in lay.cameras:
        p = tf.px(x, y)
        cv2.rectangle(img, (p[0] - 4, p[1] - 4), (p[0] + 4, p[1] + 4), CAMERA, -1)
        cv2.putText(img, cid, (p[0] - 14, p[1] + 16), FONT, 0.38, INK, 1, cv2.LINE_AA)
    text = f't = {frame.time:.1f} s' + (f'  {caption}' if caption else '')
    cv2.putText(img, text, (8, 16), FONT, 0.42, INK, 1, cv2.LINE_AA)
    return img
