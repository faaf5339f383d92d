"""Where a pixel looks in the world: pinhole rays of a pan-tilt-zoom head.

Head frame before pan/tilt: x forward along the mount heading, y left, z up. The image centre is
the optical axis; pixel x grows to the right (world -y at pan 0), pixel y grows down. Tilt turns
the axis up (REP 103: + up), then pan and the mount yaw turn it counter-clockwise seen from above.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeadView:
    """Everything needed to turn pixels into rays (a PtzState, ROS-free)."""
    pan: float                     # rad, relative to the mount heading
    tilt: float                    # rad
    zoom: float                    # magnification
    hfov: float                    # rad, horizontal field of view now
    vfov: float                    # rad
    mount_yaw: float = 0.0         # rad, world yaw of pan = 0
    mount_position: tuple[float, float, float] = (0.0, 0.0, 6.0)  # m, optical centre
    pan_limits: tuple[float, float] = (-math.pi, math.pi)
    tilt_limits: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    zoom_limits: tuple[float, float] = (1.0, 30.0)
    max_pan_rate: float = 10 * math.pi / 180
    max_tilt_rate: float = 10 * math.pi / 180
    moving: bool = False

    def validate(self) -> None:
        for name in ('pan', 'tilt', 'zoom', 'hfov', 'vfov', 'mount_yaw'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'head state {name} is not finite: {getattr(self, name)}')
        if not (0 < self.hfov < math.pi and 0 < self.vfov < math.pi):
            raise ValueError(f'head state fov must be in (0, pi): hfov {self.hfov}, vfov {self.vfov}')

    @property
    def yaw(self) -> float:
        """World yaw of the optical axis."""
        return wrap(self.mount_yaw + self.pan)


def wrap(angle: float) -> float:
    """Angle in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def pixel_ray(head: HeadView, u: float, v: float, width: int, height: int) -> np.ndarray:
    """Unit world direction through pixel (u, v) of a width x height image."""
    fx = (width / 2.0) / math.tan(head.hfov / 2.0)
    fy = (height / 2.0) / math.tan(head.vfov / 2.0)
    d = np.array([1.0, -(u - width / 2.0) / fx, -(v - height / 2.0) / fy])
    ct, st = math.cos(head.tilt), math.sin(head.tilt)
    fwd, up = ct * d[0] - st * d[2], st * d[0] + ct * d[2]
    cy, sy = math.cos(head.yaw), math.sin(head.yaw)
    world = np.array([cy * fwd - sy * d[1], sy * fwd + cy * d[1], up])
    return world / np.linalg.norm(world)


def ray_angles(ray: np.ndarray) -> tuple[float, float]:
    """(bearing = world yaw, elevation) of a direction."""
    return math.atan2(ray[1], ray[0]), math.atan2(ray[2], math.hypot(ray[0], ray[1]))


def ground_point(head: HeadView, ray: np.ndarray) -> tuple[float, float, float] | None:
    """Where the ray from the mount meets z = 0, or None if it points at or above the horizon."""
    if ray[2] >= -1e-9:
        return None
    p = np.asarray(head.mount_position, dtype=np.float64)
    t = -p[2] / ray[2]
    g = p + t * ray
    return (float(g[0]), float(g[1]), 0.0)


def direction(bearing: float, elevation: float) -> np.ndarray:
    ce = math.cos(elevation)
    return np.array([ce * math.cos(bearing), ce * math.sin(bearing), math.sin(elevation)])


def angle_between(b1: float, e1: float, b2: float, e2: float) -> float:
    """Great-circle angle between two (bearing, elevation) directions, rad."""
    a, b = direction(b1, e1), direction(b2, e2)
    # atan2(|a x b|, a.b) stays accurate for tiny angles, where acos(a.b) loses half the digits.
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


def angles_to_world(head: HeadView, bearing: float, elevation: float) -> tuple[float, float]:
    """(pan, tilt) that put the direction on the optical axis, clamped to the head's limits."""
    pan = wrap(bearing - head.mount_yaw)
    pan = min(max(pan, head.pan_limits[0]), head.pan_limits[1])
    tilt = min(max(elevation, head.tilt_limits[0]), head.tilt_limits[1])
    return pan, tilt


def bearing_to_point(head: HeadView, point) -> tuple[float, float]:
    """(bearing, elevation) from the mount to a world point."""
    d = np.asarray(point, dtype=np.float64) - np.asarray(head.mount_position, dtype=np.float64)
    return math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))


def in_view(head: HeadView, bearing: float, elevation: float, margin: float = 0.0) -> bool:
    """Whether the direction projects inside the image (shrunk by ``margin`` of each fov)."""
    u, v = project(head, bearing, elevation)
    if u is None:
        return False
    return abs(u) <= 0.5 - margin and abs(v) <= 0.5 - margin


def project(head: HeadView, bearing: float, elevation: float):
    """Normalised image offsets (x, y) in [-0.5, 0.5] of a direction, or (None, None) if behind."""
    d = direction(bearing, elevation)
    cy, sy = math.cos(head.yaw), math.sin(head.yaw)
    fwd, left, up = cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1], d[2]
    ct, st = math.cos(head.tilt), math.sin(head.tilt)
    x_c, z_c = ct * fwd + st * up, -st * fwd + ct * up
    if x_c <= 1e-9:
        return None, None
    x = -left / x_c / (2 * math.tan(head.hfov / 2))
    y = -z_c / x_c / (2 * math.tan(head.vfov / 2))
    return x, y


def annotate_rays(head: HeadView, detections):
    """Detections with bearing and elevation of the ray through the box centre, and the ground
    point of the ray through the middle of the box's bottom edge: a standing target's foot, the
    one pixel that lies on the ground plane (the centre ray would hit the ground behind it).
    A box cut by the bottom border of the image has no reliable foot and gets no ground point."""
    out = []
    for det in detections:
        ray = pixel_ray(head, det.cx, det.cy, det.image_width, det.image_height)
        b, e = ray_angles(ray)
        bottom = det.cy + det.height / 2
        foot = None
        if bottom < det.image_height - 1.0:
            foot = ground_point(head, pixel_ray(head, det.cx, bottom, det.image_width,
                                                det.image_height))
        out.append(det.with_(bearing=b, elevation=e, ground=foot))
    return out
