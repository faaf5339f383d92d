"""Sim-only geometry: camera and target arrays for the batched world model, the zoom -> FOV
law evaluated over many heads, and the 3-D boxes of targets.

The law itself is ``ptz_common.optics`` (ln tan(hfov/2) linear in ln zoom between a camera's
wide and tele ends; ``tan(hfov_wide/2) / zoom`` for the default optics); ``CameraArrays`` holds
its two coefficients per camera so the simulator evaluates it for all heads at once. The pinhole
model (axes, projection of points, pixel rays) is ``ptz_common.camera_model``; ``view.py``
projects target boxes with the same frame conventions (optical frame x right, y down, z
forward; pixels from the top-left corner, ``(W/2, H/2)`` on the optical axis).

Every function broadcasts: camera arrays carry shape (..., C), target arrays (..., T), and
pairwise results (..., C, T), so the single world and the batched worlds share one code path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ptz_common.optics import tan_half_hfov_loglinear

from .scenario import CameraSpec, TargetSpec

# A corner nearer than this (m, along the optical axis) counts as behind the camera.
NEAR = 0.2


@dataclass
class CameraArrays:
    """Static optics and mounting of C cameras, arrays of shape (..., C) (position (..., C, 3))."""
    position: np.ndarray        # m, optical centre in the world
    mount_yaw: np.ndarray       # rad
    lo: np.ndarray              # (..., C, 3) lower limits of [pan, tilt, ln zoom]
    hi: np.ndarray              # (..., C, 3) upper limits
    max_rate: np.ndarray        # (..., C, 3) rad/s, rad/s, ln-zoom per second at zoom_rate 1
    log_tan_wide: np.ndarray    # ln tan(hfov_wide / 2)
    log_tan_slope: np.ndarray   # d ln tan(hfov/2) / d ln zoom
    sensor_w: np.ndarray        # px
    sensor_h: np.ndarray        # px
    accel: np.ndarray           # (..., C, 3) max acceleration of pan, tilt (rad/s^2), ln zoom (1/s^2)
    focus_time: np.ndarray      # s out of focus after the zoom axis stops

    @staticmethod
    def from_specs(cams: Sequence[CameraSpec]) -> 'CameraArrays':
        f = lambda xs: np.asarray(xs, dtype=np.float64)
        lz0 = f([math.log(c.zoom_limits[0]) for c in cams])
        lz1 = f([math.log(c.zoom_limits[1]) for c in cams])
        law = f([c.optics.loglinear() for c in cams]).reshape(-1, 2)
        return CameraArrays(
            position=f([(c.position[0], c.position[1], c.height) for c in cams]),
            mount_yaw=f([c.mount_yaw for c in cams]),
            lo=np.stack([f([c.pan_limits[0] for c in cams]), f([c.tilt_limits[0] for c in cams]), lz0], -1),
            hi=np.stack([f([c.pan_limits[1] for c in cams]), f([c.tilt_limits[1] for c in cams]), lz1], -1),
            max_rate=np.stack([f([c.max_pan_rate for c in cams]), f([c.max_tilt_rate for c in cams]),
                               (lz1 - lz0) / f([c.zoom_time for c in cams])], -1),
            log_tan_wide=law[:, 0], log_tan_slope=law[:, 1],
            sensor_w=f([c.sensor_size[0] for c in cams]), sensor_h=f([c.sensor_size[1] for c in cams]),
            accel=np.stack([f([c.max_pan_accel for c in cams]), f([c.max_tilt_accel for c in cams]),
                            f([c.max_zoom_accel for c in cams]) * (lz1 - lz0) / f([c.zoom_time for c in cams])], -1),
            focus_time=f([c.focus_time for c in cams]))

    @staticmethod
    def stack(items: Sequence['CameraArrays']) -> 'CameraArrays':
        """Stack per-world arrays (all with C cameras) along a new leading world axis."""
        return CameraArrays(**{k: np.stack([getattr(a, k) for a in items])
                               for k in CameraArrays.__dataclass_fields__})


@dataclass
class TargetArrays:
    """Static properties of T targets, arrays of shape (..., T)."""
    size: np.ndarray            # (..., T, 3) m, length, width, height
    difficulty: np.ndarray
    speed: np.ndarray           # m/s
    is_vehicle: np.ndarray      # bool

    @staticmethod
    def from_specs(targets: Sequence[TargetSpec]) -> 'TargetArrays':
        return TargetArrays(
            size=np.asarray([t.size for t in targets], dtype=np.float64).reshape(-1, 3),
            difficulty=np.asarray([t.difficulty for t in targets], dtype=np.float64),
            speed=np.asarray([t.speed for t in targets], dtype=np.float64),
            is_vehicle=np.asarray([t.class_name == 'vehicle' for t in targets], dtype=bool))


def tan_half_hfov(cam: CameraArrays, log_zoom: np.ndarray) -> np.ndarray:
    """tan(hfov / 2) at the given ln zoom, shape (..., C)."""
    return tan_half_hfov_loglinear(cam.log_tan_wide, cam.log_tan_slope, log_zoom, cam.lo[..., 2])


def focal_px(cam: CameraArrays, log_zoom: np.ndarray, image_w=None) -> np.ndarray:
    """Focal length in pixels of an image ``image_w`` wide (default: the sensor)."""
    w = cam.sensor_w if image_w is None else image_w
    return 0.5 * w / tan_half_hfov(cam, log_zoom)


def target_corners(xy: np.ndarray, heading: np.ndarray, size: np.ndarray) -> np.ndarray:
    """The 8 corners of each target's 3-D box, (..., T, 8, 3)."""
    ch, sh = np.cos(heading)[..., None], np.sin(heading)[..., None]
    hl, hw, h = size[..., 0:1] * 0.5, size[..., 1:2] * 0.5, size[..., 2:3]
    a = np.array([1, 1, -1, -1, 1, 1, -1, -1], dtype=np.float64) * hl
    b = np.array([1, -1, 1, -1, 1, -1, 1, -1], dtype=np.float64) * hw
    z = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=np.float64) * h
    x = xy[..., 0:1] + a * ch - b * sh
    y = xy[..., 1:2] + a * sh + b * ch
    return np.stack([x, y, z], -1)
