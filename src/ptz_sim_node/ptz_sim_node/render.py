"""OpenCV renderer: a camera's view of the world as an RGB image of any size.

Sky and ground are per-row gradients (exact for a head without roll), the ground carries a
20 m grid so pans and zooms are visible, occluders and targets are painted far to near so that
nearer things hide farther ones, haze blends colours towards the sky with distance. Each
target is drawn to fill exactly the pixel box that ``World`` projects (and that its detections
report), in its appearance colour with its texture pattern, so colour-histogram features tell
targets apart. While the head moves, the frame is smeared by the same image-speed model as the
detector's blur term.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from .confidence import haze_optical_depth
from .world import World

TEXTURES = ('solid', 'h_stripes', 'v_stripes', 'checker', 'dots', 'diagonal')
SKY_TOP, SKY_HORIZON = np.array([110, 160, 225.0]), np.array([200, 215, 230.0])
GROUND_NEAR, GROUND_FAR = np.array([96, 120, 62.0]), np.array([150, 156, 120.0])
GRID = 20.0          # m, ground grid spacing
GRID_RANGE = 400.0   # m, grid drawn up to this distance from the pole
NEAR = 0.5           # m, near clipping distance


def render(world: World, cam_index: int, width: int | None = None, height: int | None = None) -> np.ndarray:
    """The camera's current view, (height, width, 3) uint8 RGB; default size: the camera's image_size."""
    c = world.camera_index(cam_index)
    iw, ih = world.image_sizes[c]
    iw, ih = int(width or iw), int(height or ih)
    axes, fx, fy, _, _ = world.optics(c, (iw, ih))
    cam_pos = world.cam.position[c]
    vis_km = world.scenario.visibility_km
    haze_col = SKY_HORIZON

    def haze(colour, dist):
        # Koschmieder: the contrast left after dist m of air, blended towards the horizon sky.
        k = float(np.exp(-haze_optical_depth(dist, vis_km)))
        k *= math.exp(-dist / 4000.0)   # a little aerial perspective even in clear air
        return colour * k + haze_col * (1 - k)

    img = _background(axes, cam_pos, fx, fy, iw, ih, vis_km)

    def to_cam(pts):
        return (np.asarray(pts, dtype=np.float64) - cam_pos) @ axes.T

    def proj(q):
        return np.stack([0.5 * iw + fx * q[..., 0] / q[..., 2], 0.5 * ih + fy * q[..., 1] / q[..., 2]], -1)

    _grid(img, world, c, to_cam, proj)

    items = []   # (distance, draw function)
    for o in world.scenario.occluders:
        d = math.hypot(o.position[0] - cam_pos[0], o.position[1] - cam_pos[1])
        items.append((d, lambda o=o, d=d: _draw_occluder(img, o, to_cam, proj, haze, d, fx, fy)))
    v = world.view()
    sx, sy = iw / world.cam.sensor_w[c], ih / world.cam.sensor_h[c]
    for i, t in enumerate(world.scenario.targets):
        if not v.in_view[c, i]:
            continue   # partly visible targets are drawn whole and clipped by OpenCV
        u0, u1, v0, v1 = _full_box(world, c, i)
        d = float(v.distance[c, i])
        items.append((d, lambda t=t, b=(u0 * sx, u1 * sx, v0 * sy, v1 * sy), d=d:
                      _draw_target(img, t, *b, haze, d)))
    for _, draw in sorted(items, key=lambda it: -it[0]):
        draw()
    _blur(img, world, c, fx)
    return img


def _background(axes, cam_pos, fx, fy, iw, ih, vis_km):
    rows = np.arange(ih, dtype=np.float64) + 0.5
    yn = (rows - 0.5 * ih) / fy
    d = axes[2][None, :] + yn[:, None] * axes[1][None, :]            # ray through the centre column
    elev = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    col = np.empty((ih, 3))
    sky = elev >= 0
    s = np.clip(elev[sky] / 0.6, 0, 1)[:, None]
    col[sky] = SKY_HORIZON * (1 - s) + SKY_TOP * s
    g = ~sky
    dist = cam_pos[2] / np.maximum(np.tan(-elev[g]), 1e-4)
    k = np.clip(np.log1p(dist / 20.0) / np.log1p(GRID_RANGE / 20.0), 0, 1)[:, None]
    ground = GROUND_NEAR * (1 - k) + GROUND_FAR * k
    hz = np.exp(-haze_optical_depth(dist, vis_km))[:, None]
    col[g] = ground * hz + SKY_HORIZON * (1 - hz)
    column = np.ascontiguousarray(col.astype(np.uint8)[:, None, :])
    return cv2.resize(column, (iw, ih), interpolation=cv2.INTER_NEAREST)


def _grid(img, world, c, to_cam, proj):
    """Ground grid lines, clipped to the near plane in the camera frame, drawn in one call."""
    cx, cy = world.cam.position[c, 0], world.cam.position[c, 1]
    b = world.bounds
    x0, x1 = max(b[0], cx - GRID_RANGE), min(b[2], cx + GRID_RANGE)
    y0, y1 = max(b[1], cy - GRID_RANGE), min(b[3], cy + GRID_RANGE)
    xs = np.arange(math.ceil(x0 / GRID) * GRID, x1 + 1e-9, GRID)
    ys = np.arange(math.ceil(y0 / GRID) * GRID, y1 + 1e-9, GRID)
    a = np.concatenate([np.stack([xs, np.full_like(xs, y0)], -1), np.stack([np.full_like(ys, x0), ys], -1)])
    e = np.concatenate([np.stack([xs, np.full_like(xs, y1)], -1), np.stack([np.full_like(ys, x1), ys], -1)])
    if a.size == 0:
        return
    q0 = to_cam(np.concatenate([a, np.zeros((len(a), 1))], 1))
    q1 = to_cam(np.concatenate([e, np.zeros((len(e), 1))], 1))
    z0, z1 = q0[:, 2:3], q1[:, 2:3]
    keep = ((z0 >= NEAR) | (z1 >= NEAR))[:, 0]
    with np.errstate(divide='ignore', invalid='ignore'):
        q0 = np.where(z0 < NEAR, q0 + (q1 - q0) * (NEAR - z0) / (z1 - z0), q0)
        q1 = np.where(z1 < NEAR, q1 + (q0 - q1) * (NEAR - z1) / (z0 - z1), q1)
    q0, q1 = q0[keep], q1[keep]
    if not len(q0):
        return
    pts = np.clip(np.stack([proj(q0), proj(q1)], 1), -1e5, 1e5)
    cv2.polylines(img, list(np.round(pts).astype(np.int32)), False, (120, 138, 92), 1, cv2.LINE_AA)


def _pt(uv):
    return (int(round(min(max(uv[0], -1e6), 1e6))), int(round(min(max(uv[1], -1e6), 1e6))))


def _full_box(world: World, c: int, i: int):
    """Unclipped sensor-pixel box (u0, u1, v0, v1) of target i, from the same corner geometry
    as the world's view (the view clips boxes at the border; drawing needs them whole)."""
    world.view()
    g = world._geo
    axes, f, _, sw, sh = world.optics(c, (int(world.cam.sensor_w[c]), int(world.cam.sensor_h[c])))
    q = (g.corners[:, 8 * i:8 * i + 8].T - world.cam.position[c]) @ axes.T   # (8, 3) optical frame
    z = np.maximum(q[:, 2], 0.2)
    u = f * q[:, 0] / z + 0.5 * sw
    v = f * q[:, 1] / z + 0.5 * sh
    return float(u.min()), float(u.max()), float(v.min()), float(v.max())


def _shade(colour, k):
    return tuple(int(min(max(x * k, 0), 255)) for x in colour)


def _draw_target(img, t, u0, u1, v0, v1, haze, dist):
    base = haze(np.asarray(t.appearance.color, dtype=np.float64), dist)
    col, dark, light = _shade(base, 1.0), _shade(base, 0.55), _shade(base, 1.35)
    w, h = u1 - u0, v1 - v0
    if w < 1.5 or h < 1.5:
        cv2.rectangle(img, (int(u0), int(v0)), (int(math.ceil(u1)), int(math.ceil(v1))), col, -1)
        return
    r = lambda a, b, cc, d, colour: cv2.rectangle(img, (int(round(a)), int(round(b))),
                                                  (int(round(cc)) - 1, int(round(d)) - 1), colour, -1)
    if t.class_name == 'person':
        head_h = 0.17 * h
        cv2.ellipse(img, (int(round((u0 + u1) / 2)), int(round(v0 + head_h / 2))),
                    (max(1, int(0.22 * w)), max(1, int(head_h / 2))), 0, 0, 360, (205, 170, 140), -1)
        r(u0, v0 + head_h, u1, v0 + 0.6 * h, col)                      # torso: the target's colour
        r(u0 + 0.1 * w, v0 + 0.6 * h, u0 + 0.45 * w, v1, dark)         # legs
        r(u0 + 0.55 * w, v0 + 0.6 * h, u1 - 0.1 * w, v1, dark)
        _pattern(img, t.appearance.texture, u0, v0 + head_h, u1, v0 + 0.6 * h, dark, light)
    else:
        roof = v0 + 0.35 * h
        r(u0 + 0.12 * w, v0, u1 - 0.12 * w, roof, _shade(base, 0.8))   # cabin
        r(u0 + 0.2 * w, v0 + 0.08 * h, u1 - 0.2 * w, roof - 0.05 * h, (60, 70, 80))  # windows
        r(u0, roof, u1, v1 - 0.15 * h, col)                            # body
        r(u0 + 0.05 * w, v1 - 0.2 * h, u0 + 0.3 * w, v1, (30, 30, 30))  # wheels
        r(u1 - 0.3 * w, v1 - 0.2 * h, u1 - 0.05 * w, v1, (30, 30, 30))
        _pattern(img, t.appearance.texture, u0, roof, u1, v1 - 0.2 * h, dark, light)


def _pattern(img, texture, u0, v0, u1, v1, dark, light):
    """Texture ids (TEXTURES): drawn inside (u0, v0)-(u1, v1) only."""
    w, h = u1 - u0, v1 - v0
    if texture == 0 or w < 4 or h < 4:
        return
    x0, y0, x1, y1 = int(round(u0)), int(round(v0)), int(round(u1)) - 1, int(round(v1)) - 1
    roi = img[max(y0, 0):max(y1 + 1, 0), max(x0, 0):max(x1 + 1, 0)]
    if roi.size == 0:
        return
    hh, ww = roi.shape[:2]
    step = max(2, int(min(w, h) / 4))
    yy, xx = np.mgrid[0:hh, 0:ww]
    yy, xx = yy + max(y0, 0) - y0, xx + max(x0, 0) - x0
    if texture == 1:
        m = (yy // step) % 2 == 1
    elif texture == 2:
        m = (xx // step) % 2 == 1
    elif texture == 3:
        m = ((yy // step) + (xx // step)) % 2 == 1
    elif texture == 4:
        m = ((yy % step) < step / 2) & ((xx % step) < step / 2)
    else:
        m = ((xx + yy) // step) % 2 == 1
    roi[m] = light if texture in (2, 4) else dark


def _draw_occluder(img, o, to_cam, proj, haze, dist, fx, fy):
    x, y = o.position
    if o.kind == 'building':
        cy, sy = math.cos(o.yaw), math.sin(o.yaw)
        hl, hw = o.size[0] / 2, o.size[1] / 2
        base = [(x + a * hl * cy - b * hw * sy, y + a * hl * sy + b * hw * cy) for a, b in
                ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        wall, roof = haze(np.array([170, 160, 150.0]), dist), haze(np.array([120, 80, 70.0]), dist)
        faces = [([(*base[k], 0), (*base[(k + 1) % 4], 0), (*base[(k + 1) % 4], o.height), (*base[k], o.height)],
                  _shade(wall, 0.75 + 0.25 * ((k % 2) == 0))) for k in range(4)]
        faces.append(([(*b, o.height) for b in base], _shade(roof, 1.0)))
        order = []
        for pts, colour in faces:
            q = to_cam(pts)
            order.append((float(np.linalg.norm(q.mean(axis=0))), q, colour))
        for _, q, colour in sorted(order, key=lambda it: -it[0]):
            _fill(img, q, proj, colour)
        return
    q = to_cam([(x, y, 0.0), (x, y, o.height)])
    if q[0, 2] < NEAR or q[1, 2] < NEAR:
        return
    (ub, vb), (ut, vt) = proj(q)
    rx = fx * o.radius / q[0, 2]
    if o.kind == 'tree':
        trunk, crown = haze(np.array([95, 70, 45.0]), dist), haze(np.array([45, 95, 45.0]), dist)
        ry = max(1, int(abs(vb - vt) * 0.35))
        vc = vt + 0.35 * (vb - vt)
        cv2.rectangle(img, _pt((ub - max(1, rx * 0.2), vc)), _pt((ub + max(1, rx * 0.2), vb)), _shade(trunk, 1), -1)
        cv2.ellipse(img, _pt((ub, vc)), (max(1, int(rx)), ry), 0, 0, 360, _shade(crown, 1), -1)
    else:
        rock = haze(np.array([125, 120, 112.0]), dist)
        cv2.ellipse(img, _pt((ub, (vb + vt) / 2)), (max(1, int(rx)), max(1, int(abs(vb - vt) / 2))),
                    0, 0, 360, _shade(rock, 1), -1)


def _fill(img, q, proj, colour):
    if np.any(q[:, 2] < NEAR):
        return
    pts = proj(q)
    if not np.all(np.isfinite(pts)) or np.abs(pts).max() > 1e6:
        return
    cv2.fillPoly(img, [np.round(pts).astype(np.int32)], colour, cv2.LINE_AA)


def _blur(img, world: World, c: int, fx: float):
    """Smear the frame while the head slews, with the detector model's exposure."""
    rates = world.head.current[c]
    ux, uy = abs(rates[0]) * fx, abs(rates[1]) * fx
    kx = int(round(world.params.exposure * ux))
    ky = int(round(world.params.exposure * uy))
    if kx >= 2 or ky >= 2:
        cv2.blur(img, (max(1, kx), max(1, ky)), dst=img)


def main(argv=None) -> None:
    """``python -m ptz_sim_node.render --scenario demo --out views.png``: every camera's view of a
    scenario at reset, side by side, plus each camera zoomed on its best-seen target."""
    import argparse

    from ptz_common.command import HeadCommand

    from .catalog import resolve
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument('--scenario', default='demo', help='shipped name, YAML path or suite:<name>:<seed>:<index>')
    ap.add_argument('--out', required=True)
    ap.add_argument('--size', default='480x270')
    args = ap.parse_args(argv)
    w_px, h_px = (int(x) for x in args.size.split('x'))
    world = World(resolve(args.scenario), seed=0)
    top = [render(world, c, w_px, h_px) for c in range(world.num_cameras)]
    exp = world.view().expected
    for c in range(world.num_cameras):
        if exp[c].max() > 0:
            tid = world.target_ids[int(exp[c].argmax())]
            pan, tilt = world.pan_tilt_towards(c, world.target_center(tid))
            d = float(np.linalg.norm(world.target_center(tid) - world.cam.position[c]))
            zmin, zmax = world.scenario.cameras[c].zoom_limits
            world.command(c, HeadCommand.absolute(pan, tilt, min(zmax, max(zmin, d / 12.0))))
    world.advance(30.0)
    bottom = [render(world, c, w_px, h_px) for c in range(world.num_cameras)]
    sheet = np.concatenate([np.concatenate(top, 1), np.concatenate(bottom, 1)], 0)
    cv2.imwrite(args.out, cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    print(args.out)


if __name__ == '__main__':
    main()
