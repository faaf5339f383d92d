"""Line-of-sight occlusion by trees, rocks (vertical cylinders) and buildings (oriented boxes).

The occluded fraction of a target seen from a camera is the share of 9 sample points on the
target's silhouette (3 heights x 3 lateral offsets, across the line of sight) whose segment to
the camera passes through an occluder below its top. Occlusion depends only on where the
camera's optical centre and the target are, not on pan/tilt/zoom, so a world with static
targets computes it once per reset. Targets do not occlude each other (documented limitation).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .scenario import OccluderSpec

_HEIGHTS = np.array([0.15, 0.5, 0.85])
_LATERAL = np.array([-0.8, 0.0, 0.8])   # fraction of the half extent across the line of sight


@dataclass
class OccluderArrays:
    """K occluders per world, arrays (..., K); padding entries have height -1 and never block."""
    center: np.ndarray      # (..., K, 2)
    height: np.ndarray
    is_box: np.ndarray      # bool
    radius: np.ndarray      # cylinders
    half: np.ndarray        # (..., K, 2) box half length, half width
    yaw: np.ndarray

    @staticmethod
    def from_specs(occs: Sequence[OccluderSpec], pad_to: int = 0) -> 'OccluderArrays':
        k = max(len(occs), pad_to)
        a = OccluderArrays(center=np.zeros((k, 2)), height=-np.ones(k), is_box=np.zeros(k, bool),
                           radius=np.zeros(k), half=np.zeros((k, 2)), yaw=np.zeros(k))
        for i, o in enumerate(occs):
            a.center[i] = o.position
            a.height[i] = o.height
            a.is_box[i] = o.kind == 'building'
            a.radius[i] = o.radius
            a.half[i] = (o.size[0] / 2, o.size[1] / 2)
            a.yaw[i] = o.yaw
        return a

    @staticmethod
    def stack(items: Sequence['OccluderArrays']) -> 'OccluderArrays':
        return OccluderArrays(**{k: np.stack([getattr(a, k) for a in items])
                                 for k in OccluderArrays.__dataclass_fields__})

    @property
    def count(self) -> int:
        return int(self.height.shape[-1])


def sample_points(cam_pos, xy, heading, size):
    """Silhouette sample points of every target as seen from every camera: (..., C, T, 9, 3)."""
    rel = xy[..., None, :, :] - cam_pos[..., :, None, :2]                   # (..., C, T, 2)
    dist = np.maximum(np.linalg.norm(rel, axis=-1, keepdims=True), 1e-6)
    perp = np.stack([-rel[..., 1], rel[..., 0]], -1) / dist                 # across the line of sight
    ch, sh = np.cos(heading)[..., None, :], np.sin(heading)[..., None, :]
    along = np.abs(perp[..., 0] * ch + perp[..., 1] * sh)
    across = np.abs(-perp[..., 0] * sh + perp[..., 1] * ch)
    half = 0.5 * (size[..., None, :, 0] * along + size[..., None, :, 1] * across)   # (..., C, T)
    lat = half[..., None] * np.repeat(_LATERAL, 3)                          # (..., C, T, 9)
    z = size[..., None, :, 2, None] * np.tile(_HEIGHTS, 3)
    px = xy[..., None, :, None, 0] + perp[..., None, 0] * lat
    py = xy[..., None, :, None, 1] + perp[..., None, 1] * lat
    return np.stack([px, py, np.broadcast_to(z, px.shape)], -1)


def occluded_fraction(cam_pos: np.ndarray, xy: np.ndarray, heading: np.ndarray, size: np.ndarray,
                      occ: OccluderArrays) -> np.ndarray:
    """Fraction (0..1) of each target hidden from each camera, (..., C, T)."""
    lead = np.broadcast_shapes(cam_pos.shape[:-2], xy.shape[:-2])
    c, t = cam_pos.shape[-2], xy.shape[-2]
    if occ.count == 0 or not np.any(occ.height > 0):
        return np.zeros(lead + (c, t))
    pts = sample_points(cam_pos, xy, heading, size)                         # (..., C, T, S, 3)
    a = cam_pos[..., :, None, None, None, :]                                # (..., C, 1, 1, 1, 3)
    b = pts[..., None, :]                                                   # (..., C, T, S, 1, 3)
    ex = lambda arr: arr[..., None, None, None, :]                          # (..., 1, 1, 1, K)
    ox, oy = ex(occ.center[..., 0]), ex(occ.center[..., 1])
    cy, sy = np.cos(ex(occ.yaw)), np.sin(ex(occ.yaw))
    # Segment in each occluder's own frame (boxes are rotated by yaw; cylinders do not care).
    ax, ay = a[..., 0] - ox, a[..., 1] - oy
    bx, by = b[..., 0] - ox, b[..., 1] - oy
    axr, ayr = ax * cy + ay * sy, -ax * sy + ay * cy
    bxr, byr = bx * cy + by * sy, -bx * sy + by * cy
    dx, dy = bxr - axr, byr - ayr
    # Only the kinds present are tested (a world of trees alone skips the slab test).
    any_box = bool(np.any(occ.is_box & (occ.height > 0)))
    any_cyl = bool(np.any(~occ.is_box & (occ.height > 0)))
    if any_cyl:
        # Cylinder: solve |a + t d| = r.
        r = ex(occ.radius)
        qa = dx * dx + dy * dy
        qb = 2 * (axr * dx + ayr * dy)
        qc = axr * axr + ayr * ayr - r * r
        disc = qb * qb - 4 * qa * qc
        sq = np.sqrt(np.maximum(disc, 0.0))
        qa_s = np.maximum(qa, 1e-12)
        c0, c1 = (-qb - sq) / (2 * qa_s), (-qb + sq) / (2 * qa_s)
        c_hit = disc > 0
    if any_box:
        # Box: slab test on both axes.
        hx, hy = ex(occ.half[..., 0]), ex(occ.half[..., 1])
        with np.errstate(divide='ignore', invalid='ignore'):
            tx0, tx1 = (-hx - axr) / dx, (hx - axr) / dx
            ty0, ty1 = (-hy - ayr) / dy, (hy - ayr) / dy
        big = 1e18
        par_x = np.abs(dx) < 1e-12
        par_y = np.abs(dy) < 1e-12
        inx = np.abs(axr) <= hx
        iny = np.abs(ayr) <= hy
        lx = np.where(par_x, np.where(inx, -big, big), np.minimum(tx0, tx1))
        ux = np.where(par_x, np.where(inx, big, -big), np.maximum(tx0, tx1))
        ly = np.where(par_y, np.where(iny, -big, big), np.minimum(ty0, ty1))
        uy = np.where(par_y, np.where(iny, big, -big), np.maximum(ty0, ty1))
        b0, b1 = np.maximum(lx, ly), np.minimum(ux, uy)
    if any_box and any_cyl:
        is_box = ex(occ.is_box)
        t0 = np.clip(np.where(is_box, b0, c0), 0.0, 1.0)
        t1 = np.clip(np.where(is_box, b1, c1), 0.0, 1.0)
        hit = np.where(is_box, True, c_hit) & (t1 > t0)
    elif any_box:
        t0, t1 = np.clip(b0, 0.0, 1.0), np.clip(b1, 0.0, 1.0)
        hit = t1 > t0
    else:
        t0, t1 = np.clip(c0, 0.0, 1.0), np.clip(c1, 0.0, 1.0)
        hit = c_hit & (t1 > t0)
    az, bz = a[..., 2], b[..., 2]
    zmin = np.minimum(az + t0 * (bz - az), az + t1 * (bz - az))
    blocked = np.any(hit & (zmin <= ex(occ.height)), axis=-1)                # (..., C, T, S)
    return blocked.mean(axis=-1)


class OcclusionCache:
    """Occlusion for moving targets without testing every sight line against every occluder.

    What depends only on the static poles and occluders is computed once: the bearing and the
    angular half-width of each occluder's bounding circle seen from each camera, and its nearest
    distance. A sight line to a target can only be blocked by an occluder whose angular interval
    overlaps the target's (its own bounding circle) and that is nearer than the target's far
    side, so only those (camera, target) pairs, with only those occluders, go through the exact
    test of ``occluded_fraction``. The cull is conservative: the result is exactly the full test's.
    """

    def __init__(self, cam_pos: np.ndarray, occ: OccluderArrays):
        self.cam_pos, self.occ = cam_pos, occ
        self.empty = occ.count == 0 or not np.any(occ.height > 0)
        if self.empty:
            return
        dx = occ.center[..., None, :, 0] - cam_pos[..., :, None, 0]          # (..., C, K)
        dy = occ.center[..., None, :, 1] - cam_pos[..., :, None, 1]
        d = np.hypot(dx, dy)
        rad = np.where(occ.is_box, np.hypot(occ.half[..., 0], occ.half[..., 1]), occ.radius)[..., None, :]
        # Direction (unit vector) and angular half-width (as cos, sin) of each occluder's
        # bounding circle from each camera; a camera inside the circle can be blocked anywhere.
        with np.errstate(divide='ignore', invalid='ignore'):
            self.ux, self.uy = np.where(d > 0, dx / d, 1.0), np.where(d > 0, dy / d, 0.0)
            self.sin = np.where(d > rad, rad / d, 1.0)
        self.cos = np.sqrt(1.0 - self.sin * self.sin)
        self.inside = (d <= rad) & (occ.height > 0)[..., None, :]
        self.near = np.where(occ.height[..., None, :] > 0, np.maximum(d - rad, 0.0), np.inf)

    def fraction(self, xy: np.ndarray, heading: np.ndarray, size: np.ndarray,
                 previous: np.ndarray | None = None, targets: np.ndarray | None = None,
                 pairs: np.ndarray | None = None) -> np.ndarray:
        """(..., C, T) occluded fractions, equal to ``occluded_fraction``. With ``previous`` and
        a ``targets`` mask (..., T), only those targets are recomputed (the others did not move);
        with a ``pairs`` mask (..., C, T), only those camera-target pairs."""
        cam_pos, occ = self.cam_pos, self.occ
        lead = np.broadcast_shapes(cam_pos.shape[:-2], xy.shape[:-2])
        C, T = cam_pos.shape[-2], xy.shape[-2]
        out = np.zeros(lead + (C, T)) if previous is None else previous.copy()
        if self.empty or T == 0:
            return out
        if pairs is not None and not lead and targets is None:
            # One world, a few pairs: cull only the targets concerned.
            ts = np.flatnonzero(pairs.any(axis=0))
            if len(ts) == 0:
                return out
            if len(ts) < T:
                out[:, ts] = self.fraction(xy[ts], heading[ts], size[ts], out[:, ts], pairs=pairs[:, ts])
                return out
        rx = xy[..., None, :, 0] - cam_pos[..., :, None, 0]                  # (..., C, T)
        ry = xy[..., None, :, 1] - cam_pos[..., :, None, 1]
        dist = np.hypot(rx, ry)
        rad_t = 0.5 * np.hypot(size[..., 0], size[..., 1])[..., None, :]
        with np.errstate(divide='ignore', invalid='ignore'):
            tx, ty = np.where(dist > 0, rx / dist, 1.0), np.where(dist > 0, ry / dist, 0.0)
            sin_t = np.where(dist > rad_t, rad_t / dist, 1.0)
        cos_t = np.sqrt(1.0 - sin_t * sin_t)
        # Angular overlap without angles: cos(angle between the directions) >= cos(sum of
        # the half-widths) (both half-widths <= 90 deg), with a hair of slack for rounding.
        e = lambda x: x[..., :, None, :]          # occluder arrays (..., C, K) -> (..., C, 1, K)
        f = lambda x: x[..., None]                # target arrays (..., C, T) -> (..., C, T, 1)
        dot = f(tx) * e(self.ux) + f(ty) * e(self.uy)
        cos_sum = f(cos_t) * e(self.cos) - f(sin_t) * e(self.sin)
        cand = ((dot >= cos_sum - 1e-9) | e(self.inside)) & (e(self.near) < f(dist + rad_t))
        todo = cand.any(axis=-1)
        redo = None
        if targets is not None:
            redo = np.broadcast_to(targets[..., None, :], out.shape)
        if pairs is not None:
            redo = pairs if redo is None else redo & pairs
        if redo is not None:
            todo &= redo
            out[redo & ~todo] = 0.0
        else:
            out[...] = 0.0
        if not todo.any():
            return out
        if not lead:
            # One world: the exact test on the targets and occluders concerned, without the
            # per-pair gathering that only pays off over many worlds.
            ts = np.flatnonzero(todo.any(axis=0))
            ks = np.flatnonzero(cand[:, ts].any(axis=(0, 1)))
            sub = OccluderArrays(center=occ.center[ks], height=occ.height[ks], is_box=occ.is_box[ks],
                                 radius=occ.radius[ks], half=occ.half[ks], yaw=occ.yaw[ks])
            res = occluded_fraction(cam_pos, xy[ts], heading[ts], size[ts], sub)
            block = out[:, ts]
            block[todo[:, ts]] = res[todo[:, ts]]
            out[:, ts] = block
            return out
        L = int(np.prod(lead)) if lead else 1
        sel = np.nonzero(todo.reshape(L, C, T))
        l, c, t = sel
        K = occ.count
        flat = lambda x, tail: np.broadcast_to(x, lead + tail).reshape((L,) + tail)
        cams = flat(cam_pos, (C, 3))[l, c][:, None, :]
        pts = flat(xy, (T, 2))[l, t][:, None, :]
        hd = flat(heading, (T,))[l, t][:, None]
        sz = flat(size, (T, 3))[l, t][:, None, :]
        keep = cand.reshape(L, C, T, K)[l, c, t]                             # (P, K)
        # Only the candidates: the first kc of each pair (kc = the most any pair has).
        kc = int(keep.sum(axis=1).max())
        order = np.argsort(~keep, axis=1, kind='stable')[:, :kc]
        kept = np.take_along_axis(keep, order, 1)
        pick = lambda x, tail: np.take_along_axis(flat(x, (K,) + tail)[l], order.reshape(order.shape + (1,) * len(tail)), 1)
        sub = OccluderArrays(center=pick(occ.center, (2,)),
                             height=np.where(kept, pick(occ.height, ()), -1.0),
                             is_box=pick(occ.is_box, ()), radius=pick(occ.radius, ()),
                             half=pick(occ.half, (2,)), yaw=pick(occ.yaw, ()))
        res = occluded_fraction(cams, pts, hd, sz, sub)[:, 0, 0]
        out.reshape(L, C, T)[l, c, t] = res
        return out
