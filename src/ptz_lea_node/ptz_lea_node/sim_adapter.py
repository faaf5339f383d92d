"""The LEA core on the simulator's World, without ROS: head state, detections and commands
converted exactly as lea_node converts PtzState, DetectionArray and PtzCommand.

Training and evaluation use this; lea_node never imports it (it talks to sim_node over topics).
"""
from __future__ import annotations

import math

import numpy as np
from ptz_sim_node.head import HeadCommand
from ptz_sim_node.world import World

from .detection import Detection
from .executor import MODE_ABSOLUTE, MODE_STOP, MODE_VELOCITY, HeadRequest
from .features import FeatureExtractor
from .view_geometry import HeadView, annotate_rays

SLEW_STEP = 0.5        # s: absolute moves are advanced in chunks of this until the head stops
MAX_SLEW_TIME = 40.0   # s: a full 350 deg pan at 10 deg/s takes 35 s


def head_view(world: World, cam: int) -> HeadView:
    spec = world.scenario.cameras[cam]
    hs = world.head_state(cam)
    return HeadView(pan=hs.pan, tilt=hs.tilt, zoom=hs.zoom, hfov=hs.hfov, vfov=hs.vfov,
                    mount_yaw=spec.mount_yaw,
                    mount_position=(spec.position[0], spec.position[1], spec.height),
                    pan_limits=spec.pan_limits, tilt_limits=spec.tilt_limits,
                    zoom_limits=spec.zoom_limits, max_pan_rate=spec.max_pan_rate,
                    max_tilt_rate=spec.max_tilt_rate, moving=hs.moving)


def detections(world: World, cam: int, head: HeadView | None = None,
               features: FeatureExtractor | None = None) -> list[Detection]:
    """This frame's modelled detections as LEA detections with world rays, and with appearance
    features from the rendered frame when ``features`` is given (as lea_node computes them from
    image_raw). No track ids: the ground-truth id is kept for scoring only, the LEA has to follow
    its target by appearance and position."""
    head = head or head_view(world, cam)
    dets = [Detection(class_name=d.class_name, confidence=d.confidence, cx=d.cx, cy=d.cy,
                      width=d.width, height=d.height, image_width=d.image_width,
                      image_height=d.image_height, truncated=d.truncated, truth_id=d.truth_id)
            for d in world.detections(cam)]
    dets = annotate_rays(head, dets)
    if features is not None and dets:
        from ptz_sim_node.render import render
        w, h = world.image_sizes[cam]
        img = np.ascontiguousarray(render(world, cam, w, h)[:, :, ::-1])  # RGB -> BGR
        dets = features.annotate(img, dets)
    return dets


def to_sim_command(req: HeadRequest) -> HeadCommand:
    return HeadCommand(mode=req.mode, pan=req.pan, tilt=req.tilt, zoom=req.zoom,
                       pan_rate=req.pan_rate, tilt_rate=req.tilt_rate, zoom_rate=req.zoom_rate,
                       duration=req.duration)


def execute(world: World, cam: int, req: HeadRequest) -> float:
    """Run one command to completion; returns the simulated seconds it took."""
    world.command(cam, to_sim_command(req))
    if req.mode == MODE_VELOCITY:
        world.advance(req.duration)
        return req.duration
    if req.mode == MODE_STOP:
        world.advance(0.0)
        return 0.0
    if req.mode != MODE_ABSOLUTE:
        raise ValueError(f'the LEA does not issue command mode {req.mode}')
    t = 0.0
    while t < MAX_SLEW_TIME:
        world.advance(SLEW_STEP)
        t += SLEW_STEP
        if not world.head_state(cam).moving:
            break
    # One still frame after the stop, as a real detector would see it.
    world.advance(0.1)
    return t + 0.1


def camera_bearing(world: World, cam: int, target_id: int) -> tuple[float, float]:
    """True (bearing, elevation) from the camera to the target's box centre."""
    return world.bearing_to(cam, world.target_center(target_id))


def zoom_limits(world: World, cam: int) -> tuple[float, float]:
    return world.scenario.cameras[cam].zoom_limits


def wide_hfov(world: World, cam: int) -> float:
    return world.scenario.cameras[cam].hfov_wide


def deg(x: float) -> float:
    return math.degrees(x)
