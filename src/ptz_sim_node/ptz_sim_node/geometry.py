"""Pinhole geometry of PTZ cameras on poles, vectorised over any leading batch dimensions.

World frame: x, y on the ground, z up (REP 103). A head looks along world yaw
``mount_yaw + pan`` and elevation ``tilt``. The optical frame (camN_optical_frame) is x right,
y down, z forward; pixels have the origin at the top-left corner, u right, v down, and a box's
pixel centre ``(W/2, H/2)`` is the optical axis. Zoom is optical magnification: the focal length
grows with zoom, and the horizontal FOV follows ``tan(hfov/2)`` interpolated in log space between
``hfov_wide`` (zoom_min) and ``hfov_tele`` (zoom_max) - for the default optics that is exactly
``tan(hfov_wide/2) / zoom``.

Every function broadcasts: camera arrays carry shape (..., C), target arrays (..., T), and
pairwise results (..., C, T), so the single world and the batched worlds share one code path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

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

    @staticmethod
    def from_specs(cams: Sequence[CameraSpec]) -> 'CameraArrays':
        f = lambda xs: np.asarray(xs, dtype=np.float64)
        lz0 = f([math.log(c.zoom_limits[0]) for c in cams])
        lz1 = f([math.log(c.zoom_limits[1]) for c in cams])
        ltw = f([math.log(math.tan(c.hfov_wide / 2)) for c in cams])
        ltt = f([math.log(math.tan(c.hfov_tele / 2)) for c in cams])
        span = np.maximum(lz1 - lz0, 1e-9)
        return CameraArrays(
            position=f([(c.position[0], c.position[1], c.height) for c in cams]),
            mount_yaw=f([c.mount_yaw for c in cams]),
            lo=np.stack([f([c.pan_limits[0] for c in cams]), f([c.tilt_limits[0] for c in cams]), lz0], -1),
            hi=np.stack([f([c.pan_limits[1] for c in cams]), f([c.tilt_limits[1] for c in cams]), lz1], -1),
            max_rate=np.stack([f([c.max_pan_rate for c in cams]), f([c.max_tilt_rate for c in cams]),
                               (lz1 - lz0) / f([c.zoom_time for c in cams])], -1),
            log_tan_wide=ltw, log_tan_slope=(ltt - ltw) / span,
            sensor_w=f([c.sensor_size[0] for c in cams]), sensor_h=f([c.sensor_size[1] for c in cams]))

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
    return np.exp(cam.log_tan_wide + cam.log_tan_slope * (log_zoom - cam.lo[..., 2]))


def fovs(cam: CameraArrays, log_zoom: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(hfov, vfov) in rad at the given ln zoom."""
    th = tan_half_hfov(cam, log_zoom)
    return 2 * np.arctan(th), 2 * np.arctan(th * cam.sensor_h / cam.sensor_w)


def focal_px(cam: CameraArrays, log_zoom: np.ndarray, image_w=None) -> np.ndarray:
    """Focal length in pixels of an image ``image_w`` wide (default: the sensor)."""
    w = cam.sensor_w if image_w is None else image_w
    return 0.5 * w / tan_half_hfov(cam, log_zoom)


def basis(yaw: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """Optical-frame axes in world coordinates, shape (..., 3, 3): rows right, down, forward."""
    cy, sy, ct, st = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
    zero = np.zeros_like(cy)
    right = np.stack([sy, -cy, zero], -1)
    down = np.stack([st * cy, st * sy, -ct], -1)
    fwd = np.stack([ct * cy, ct * sy, st], -1)
    return np.stack([right, down, fwd], -2)


def to_camera(points: np.ndarray, cam_pos: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """World points (..., P, 3) into every camera's optical frame: (..., C, P, 3)."""
    rel = points[..., None, :, :] - cam_pos[..., :, None, :]
    return np.einsum('...cpj,...cij->...cpi', rel, axes)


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


def project_boxes(corners: np.ndarray, cam_pos: np.ndarray, axes: np.ndarray, f_px: np.ndarray,
                  width: np.ndarray, height: np.ndarray):
    """Pixel bounding boxes of every target in every camera (sensor-sized image ``width`` x
    ``height``). Returns (u0, u1, v0, v1, front, depth), each (..., C, T); ``front`` is False when
    a corner lies behind the camera (the box is then meaningless), ``depth`` the forward distance
    of the box centre."""
    lead = corners.shape[:-3]
    t = corners.shape[-3]
    flat = corners.reshape(*lead, t * 8, 3)
    # One matmul gives all three optical coordinates of all corners for all cameras.
    c = axes.shape[-3]
    m = axes.reshape(*axes.shape[:-3], c * 3, 3)
    proj = flat @ np.swapaxes(m, -1, -2)                                    # (..., T*8, C*3)
    off = np.einsum('...cij,...cj->...ci', axes, cam_pos).reshape(*axes.shape[:-3], c * 3)
    proj = (proj - off[..., None, :]).reshape(*lead, t, 8, c, 3)
    xc, yc, zc = proj[..., 0], proj[..., 1], proj[..., 2]                   # (..., T, 8, C)
    front = np.all(zc > NEAR, axis=-2)                                      # (..., T, C)
    zs = np.where(zc > NEAR, zc, NEAR)
    fx = f_px[..., None, None, :]
    u = 0.5 * width[..., None, None, :] + fx * xc / zs
    v = 0.5 * height[..., None, None, :] + fx * yc / zs
    sw = lambda a: np.swapaxes(a, -1, -2)
    depth = zc.mean(axis=-2)
    return (sw(u.min(-2)), sw(u.max(-2)), sw(v.min(-2)), sw(v.max(-2)), sw(front), sw(depth))


def project_points(points: np.ndarray, cam_pos: np.ndarray, axes: np.ndarray, f_px, width, height,
                   fy_px=None):
    """World points (..., 3) -> pixel (u, v, in_front) in one camera's image. ``fy_px`` (default
    ``f_px``) differs only for an image whose aspect ratio is not the sensor's."""
    fy_px = f_px if fy_px is None else fy_px
    rel = np.asarray(points, dtype=np.float64) - cam_pos
    q = rel @ axes.T
    z = q[..., 2]
    front = z > 1e-6
    zs = np.where(front, z, np.nan)
    return 0.5 * width + f_px * q[..., 0] / zs, 0.5 * height + fy_px * q[..., 1] / zs, front


def pixel_rays(u, v, cam_pos: np.ndarray, axes: np.ndarray, f_px, width, height, fy_px=None):
    """Rays through pixels (u, v) of one camera: (bearing, elevation, ground_xyz, hits_ground).

    bearing is world yaw (rad, counter-clockwise from +x), elevation positive up; the ground
    point is where the ray meets z = 0 (NaN where the ray points at or above the horizon)."""
    u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
    xn = (u - 0.5 * width) / f_px
    yn = (v - 0.5 * height) / (f_px if fy_px is None else fy_px)
    d = axes[2] + xn[..., None] * axes[0] + yn[..., None] * axes[1]
    bearing = np.arctan2(d[..., 1], d[..., 0])
    elevation = np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))
    hits = d[..., 2] < -1e-9
    t = np.where(hits, -cam_pos[2] / np.where(hits, d[..., 2], -1.0), np.nan)
    ground = cam_pos + t[..., None] * d
    ground[..., 2] = np.where(hits, 0.0, np.nan)
    return bearing, elevation, ground, hits


def wrap_angle(a):
    """Angle(s) wrapped into (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=np.float64), 2 * np.pi)
