"""What every camera sees of every target right now: boxes, framing, blur and expected
confidence, as (..., C, T) arrays. One function shared by the single World and BatchSim, so
the two can only disagree by a bug the agreement test would catch."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptz_common.kinematics import HeadArrays

from . import confidence as conf_model
from .geometry import NEAR, CameraArrays, TargetArrays, tan_half_hfov, target_corners


@dataclass
class View:
    """Per (camera, target) pair, in sensor pixels of each camera (origin top-left)."""
    u0: np.ndarray          # visible (clipped) box, px
    u1: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    full_h: np.ndarray      # px, unclipped box height
    inside: np.ndarray      # fraction of the box area inside the image
    in_view: np.ndarray     # bool: in front of the camera and partly inside the image
    truncated: np.ndarray   # bool: the box is cut by the image border
    x_off: np.ndarray       # visible box centre, (cx - W/2) / W
    y_off: np.ndarray
    area: np.ndarray        # visible box area / image area
    distance: np.ndarray    # m, optical centre to target centre
    blur_px: np.ndarray     # smear during the exposure, px
    occluded: np.ndarray    # fraction hidden by occluders (exact where in view; see compute_view)
    expected: np.ndarray    # noise-free confidence (0 out of view)


_clip = getattr(np, '_core', np).umath.clip   # the ufunc: np.clip's Python wrapper costs more than the work


@dataclass
class PairGeometry:
    """Camera-to-target offsets that change only when targets move (cached between steps)."""
    corners: np.ndarray     # (..., 3, T * 8) world box corners (x, y, z rows), target-major, m
    size: np.ndarray        # (..., C, 2, 1) sensor width, height, px
    rx: np.ndarray          # (..., C, T) target footprint centre minus the pole, m
    ry: np.ndarray
    g2: np.ndarray          # squared ground distance
    distance: np.ndarray    # m, optical centre to the target's centre


def pair_geometry(cam: CameraArrays, tgt: TargetArrays, xy: np.ndarray, heading: np.ndarray) -> PairGeometry:
    corners = target_corners(xy, heading, tgt.size)                         # (..., T, 8, 3)
    rx = xy[..., None, :, 0] - cam.position[..., :, None, 0]
    ry = xy[..., None, :, 1] - cam.position[..., :, None, 1]
    g2 = rx * rx + ry * ry
    dz_c = cam.position[..., :, None, 2] - 0.5 * tgt.size[..., None, :, 2]
    flat = corners.reshape(*corners.shape[:-3], -1, 3)
    return PairGeometry(corners=np.ascontiguousarray(np.swapaxes(flat, -1, -2)),
                        size=np.stack([cam.sensor_w, cam.sensor_h], -1)[..., None], rx=rx, ry=ry, g2=g2, distance=np.sqrt(g2 + dz_c * dz_c))


def compute_view(cam: CameraArrays, head: HeadArrays, tgt: TargetArrays, geo: PairGeometry,
                 vel: np.ndarray, occluded, visibility_km,
                 params: conf_model.ConfidenceParams) -> View:
    """Everything about the current frame. Written with plain elementwise numpy because the
    single world calls it once per step on tiny arrays, where per-call overhead dominates.

    ``occluded`` is the (..., C, T) occluded fraction, or a function ``occluded(in_view)`` that
    returns it given the pairs in view: occlusion only changes the confidence of a pair in view,
    so the single World computes it only for those (the exact test is the costliest part of a
    step on the complex suite), and the view's ``occluded`` is exact where ``in_view``."""
    pos = head.pos
    yaw = cam.mount_yaw + pos[..., 0]
    tilt = pos[..., 1]
    cy, sy, ct, st = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
    size = geo.size
    W, H = size[..., 0, :], size[..., 1, :]
    fpx = 0.5 * cam.sensor_w / tan_half_hfov(cam, pos[..., 2])
    # Optical-frame axes as rows: right = (sy, -cy, 0), down = (st cy, st sy, -ct),
    # forward = (ct cy, ct sy, st); one matmul then projects every corner into every camera.
    lead, ncam = yaw.shape[:-1], yaw.shape[-1]
    rot = np.empty(lead + (ncam, 3, 3))
    rot[..., 0, 0], rot[..., 0, 1], rot[..., 0, 2] = sy, -cy, 0.0
    rot[..., 1, 0], rot[..., 1, 1], rot[..., 1, 2] = st * cy, st * sy, -ct
    rot[..., 2, 0], rot[..., 2, 1], rot[..., 2, 2] = ct * cy, ct * sy, st
    off = (rot @ cam.position[..., :, :, None])                             # (..., C, 3, 1)
    rot = rot.reshape(lead + (ncam * 3, 3))
    q = (rot @ geo.corners).reshape(lead + (ncam, 3, -1)) - off             # (..., C, 3, T*8)
    q = q.reshape(lead + (ncam, 3, -1, 8))                                  # (..., C, 3, T, 8)
    zc = q[..., 2, :, :]
    front = zc.min(axis=-1) > NEAR                                          # (..., C, T)
    # u and v together: (..., C, 2, T, 8) -> box min/max (..., C, 2, T), px from the top-left.
    uv = q[..., 0:2, :, :] * (fpx[..., :, None, None, None] / np.maximum(zc, NEAR)[..., None, :, :])
    lo = uv.min(axis=-1) + 0.5 * size
    hi = uv.max(axis=-1) + 0.5 * size
    clo, chi = _clip(lo, 0.0, size), _clip(hi, 0.0, size)
    ext = chi - clo
    vis_area = ext[..., 0, :] * ext[..., 1, :]
    full = hi - lo
    full_h = full[..., 1, :]
    in_view = front & (vis_area > 0)
    if callable(occluded):
        occluded = occluded(in_view)
    inside = np.where(in_view, vis_area / np.maximum(full[..., 0, :] * full_h, 1e-9), 0.0)
    truncated = in_view & (inside < 1.0 - 1e-9)
    off_xy = np.where(in_view[..., None, :], 0.5 * (clo + chi) / size - 0.5, 0.0)
    x_off, y_off = off_xy[..., 0, :], off_xy[..., 1, :]
    area = np.where(in_view, vis_area / (W * H), 0.0)
    cu0, cv0, cu1, cv1 = clo[..., 0, :], clo[..., 1, :], chi[..., 0, :], chi[..., 1, :]

    rx, ry, g2, distance = geo.rx, geo.ry, geo.g2, geo.distance
    rates = head.current
    # Defocus: the lens hunts for focus for focus_time after the zoom stops, blurring the image
    # by defocus_blur x the box height at first, fading linearly (exact 0 once focused).
    still_z = head.still[..., 2]
    defocus = None
    if np.count_nonzero(still_z < cam.focus_time):       # some lens is still refocusing
        with np.errstate(divide='ignore', invalid='ignore'):
            defocus = np.where(cam.focus_time > 0, _clip(1.0 - still_z / cam.focus_time, 0.0, 1.0), 0.0)
    if np.count_nonzero(rates) or np.count_nonzero(vel):
        # Image speed of the target: the head's rotation against the target's own bearing rate,
        # plus the radial smear of a zoom change.
        bearing_rate = (rx * vel[..., None, :, 1] - ry * vel[..., None, :, 0]) / np.maximum(g2, 1e-6)
        fx = fpx[..., :, None]
        ux = fx * (rates[..., :, None, 0] - bearing_rate)
        uy = fx * rates[..., :, None, 1]
        radial = np.abs(rates[..., :, None, 2]) * (0.5 * full_h + np.hypot(x_off * W, y_off * H))
        blur_px = params.exposure * (np.hypot(ux, uy) + radial)
    else:
        blur_px = np.zeros_like(distance)
    if defocus is not None:
        blur_px = blur_px + (params.defocus_blur * defocus)[..., :, None] * full_h

    expected = conf_model.expected_confidence(
        full_h, full_h / H, x_off, y_off, inside, occluded, blur_px, distance,
        visibility_km, tgt.difficulty[..., None, :], params)
    expected = np.where(in_view, expected, 0.0)
    return View(u0=cu0, u1=cu1, v0=cv0, v1=cv1, full_h=full_h, inside=inside, in_view=in_view,
                truncated=truncated, x_off=x_off, y_off=y_off, area=area, distance=distance,
                blur_px=blur_px, occluded=occluded, expected=expected)
