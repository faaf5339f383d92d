"""Angles, REP 103: radians, yaw counter-clockwise from +x seen from above, elevation + up.

One wrap convention for the whole workspace: [-pi, pi). ``wrap`` is the scalar form (plain
floats, cheap), ``wrap_array`` the numpy form; both give the same numbers.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap(angle: float) -> float:
    """``angle`` in [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_array(angle):
    """Element-wise ``wrap`` of an array (or scalar), as float64."""
    return np.mod(np.asarray(angle, dtype=np.float64) + np.pi, TWO_PI) - np.pi


def direction(bearing, elevation) -> np.ndarray:
    """Unit world vector(s) (..., 3) of (bearing, elevation)."""
    b, e = np.asarray(bearing, dtype=np.float64), np.asarray(elevation, dtype=np.float64)
    ce = np.cos(e)
    return np.stack([ce * np.cos(b), ce * np.sin(b), np.sin(e)], -1)


def ray_angles(d) -> tuple:
    """(bearing, elevation) of world direction(s) (..., 3); floats for a single vector."""
    d = np.asarray(d, dtype=np.float64)
    bearing = np.arctan2(d[..., 1], d[..., 0])
    elevation = np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))
    if d.ndim == 1:
        return float(bearing), float(elevation)
    return bearing, elevation


def angle_between(b1: float, e1: float, b2: float, e2: float) -> float:
    """Great-circle angle between two (bearing, elevation) directions, rad."""
    # Scalar math: this runs per detection per frame in the comparator.
    c1, c2 = math.cos(e1), math.cos(e2)
    a = (c1 * math.cos(b1), c1 * math.sin(b1), math.sin(e1))
    b = (c2 * math.cos(b2), c2 * math.sin(b2), math.sin(e2))
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    # atan2(|a x b|, a.b) stays accurate for tiny angles, where acos(a.b) loses half the digits.
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def bearing_to_point(origin, point) -> tuple[float, float]:
    """(bearing, elevation) from ``origin`` to ``point`` (both world xyz, m)."""
    dx, dy, dz = (float(point[i]) - float(origin[i]) for i in range(3))
    return math.atan2(dy, dx), math.atan2(dz, math.hypot(dx, dy))
