"""The pinhole camera model of a pan-tilt-zoom head: pixel <-> world ray, bearing, elevation
and ground point. The LEA (rays of its detections), the planner's fusion (ground points) and
the simulator (projection and its detections' rays) all use it.

World frame: x, y on the ground, z up (REP 103). A head looks along world yaw
``mount_yaw + pan`` and elevation ``tilt``. The optical frame (camN_optical_frame) is x right,
y down, z forward; pixels have the origin at the top-left corner, u right, v down, and the
image centre ``(W/2, H/2)`` is the optical axis:

    u = W/2 + fx * x_c / z_c        v = H/2 + fy * y_c / z_c
    fx = (W/2) / tan(hfov/2)        fy = (H/2) / tan(vfov/2)

The module functions broadcast over leading batch dimensions (the simulator's cameras and
worlds); ``PinholeView`` is one head's view for one image size.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .head import HeadState


def basis(yaw, tilt) -> np.ndarray:
    """Optical-frame axes in world coordinates, shape (..., 3, 3): rows right, down, forward."""
    yaw, tilt = np.asarray(yaw, dtype=np.float64), np.asarray(tilt, dtype=np.float64)
    cy, sy, ct, st = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
    zero = np.zeros_like(cy)
    right = np.stack([sy, -cy, zero], -1)
    down = np.stack([st * cy, st * sy, -ct], -1)
    fwd = np.stack([ct * cy, ct * sy, st], -1)
    return np.stack([right, down, fwd], -2)


def project_points(points, cam_pos: np.ndarray, axes: np.ndarray, f_px, width, height,
                   fy_px=None):
    """World points (..., 3) -> pixel (u, v, in_front) in one camera's image; u, v are NaN
    behind the camera. ``fy_px`` defaults to ``f_px`` (square pixels)."""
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


@dataclass(frozen=True)
class PinholeView:
    """One head's pinhole view for a ``width`` x ``height`` image."""
    position: np.ndarray     # (3,) m, optical centre in the world
    axes: np.ndarray         # (3, 3) rows right, down, forward in world coordinates
    fx: float                # px
    fy: float                # px
    width: float             # px
    height: float            # px

    @staticmethod
    def from_state(head: HeadState, width: float = 1.0, height: float = 1.0) -> 'PinholeView':
        """The view of a head state; the default 1 x 1 image gives normalised coordinates."""
        return PinholeView(position=np.asarray(head.mount_position, dtype=np.float64),
                           axes=basis(head.mount_yaw + head.pan, head.tilt),
                           fx=0.5 * width / math.tan(head.hfov / 2.0),
                           fy=0.5 * height / math.tan(head.vfov / 2.0),
                           width=float(width), height=float(height))

    def ray(self, u, v) -> np.ndarray:
        """Unit world direction(s) through pixel(s) (u, v)."""
        xn = (np.asarray(u, dtype=np.float64) - 0.5 * self.width) / self.fx
        yn = (np.asarray(v, dtype=np.float64) - 0.5 * self.height) / self.fy
        d = self.axes[2] + xn[..., None] * self.axes[0] + yn[..., None] * self.axes[1]
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def rays(self, u, v):
        """``pixel_rays`` of this view: (bearing, elevation, ground_xyz, hits_ground)."""
        return pixel_rays(u, v, self.position, self.axes, self.fx, self.width, self.height, self.fy)

    def angles(self, u: float, v: float) -> tuple[float, float]:
        """(bearing, elevation) of the ray through one pixel."""
        b, e, _, _ = self.rays(u, v)
        return float(b), float(e)

    def ground(self, u: float, v: float) -> tuple[float, float, float] | None:
        """Where the ray through one pixel meets z = 0, or None at or above the horizon."""
        _, _, g, hits = self.rays(u, v)
        return (float(g[0]), float(g[1]), 0.0) if bool(hits) else None

    def pixel(self, points):
        """World point(s) -> (u, v, in_front)."""
        return project_points(points, self.position, self.axes, self.fx, self.width, self.height,
                              self.fy)

    def offsets(self, bearing: float, elevation: float):
        """Image offsets ((u - W/2) / W, (v - H/2) / H) of a world direction, each in
        [-0.5, 0.5] inside the image, or (None, None) behind the camera."""
        ce = math.cos(elevation)
        d = (ce * math.cos(bearing), ce * math.sin(bearing), math.sin(elevation))
        a = self.axes
        zc = a[2, 0] * d[0] + a[2, 1] * d[1] + a[2, 2] * d[2]
        if zc <= 1e-9:
            return None, None
        xc = a[0, 0] * d[0] + a[0, 1] * d[1] + a[0, 2] * d[2]
        yc = a[1, 0] * d[0] + a[1, 1] * d[1] + a[1, 2] * d[2]
        return float(self.fx * xc / zc / self.width), float(self.fy * yc / zc / self.height)

    def in_view(self, bearing: float, elevation: float, margin: float = 0.0) -> bool:
        """Whether a direction projects inside the image shrunk by ``margin`` of each side."""
        x, y = self.offsets(bearing, elevation)
        return x is not None and abs(x) <= 0.5 - margin and abs(y) <= 0.5 - margin
