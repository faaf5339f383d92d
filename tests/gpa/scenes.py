"""Planner inputs for the GPA tests, built directly (no simulator, no tracker): seeded random
layouts like the scenario suites' (poles 150 m apart on y = 0 facing +y), with sightings wherever
a target lies in a camera's current view."""
from __future__ import annotations

import math

import numpy as np

from ptz_common.head import HeadState
from ptz_gpa_node.observation import (LEA_ENHANCING, LEA_IDLE, CameraObservation, GlobalTarget,
                                      LeaReport, PlannerInput, Sighting)

DEG = math.pi / 180.0


def head(i: int, x: float, y: float = 0.0, **kw) -> HeadState:
    pose = dict(mount_x=x, mount_y=y, mount_yaw=90 * DEG, tilt=-2 * DEG, camera_id=f'cam{i}')
    pose.update(kw)
    return HeadState(**pose)


def planner_input(heads, leas=None, stamp: float = 0.0) -> PlannerInput:
    leas = leas or [LeaReport()] * len(heads)
    return PlannerInput(stamp, tuple(CameraObservation(h.camera_id, h, lea=lea)
                                     for h, lea in zip(heads, leas)))


def sighting(h: HeadState, xy, confidence: float = 0.5) -> Sighting:
    """The sighting camera ``h`` makes of a ground point."""
    dx, dy = xy[0] - h.mount_x, xy[1] - h.mount_y
    return Sighting(h.camera_id, confidence, math.atan2(dy, dx),
                    math.atan2(-h.mount_z, math.hypot(dx, dy)), area_ratio=0.01)


def random_scene(n_cam: int, n_tgt: int, seed: int = 0, unknown: float = 0.1):
    """(PlannerInput, targets): n_cam heads, n_tgt targets; a fraction ``unknown`` of the sighted
    targets has no position (only its sightings)."""
    rng = np.random.default_rng(seed)
    x0 = -75.0 * (n_cam - 1)
    zooms = rng.uniform(1, 5, n_cam)
    heads = [head(i, x0 + 150.0 * i, pan=float(rng.uniform(-20, 20)) * DEG, zoom=float(z),
                  hfov=2 * math.atan(math.tan(30 * DEG) / z)) for i, z in enumerate(zooms)]
    leas = [LeaReport(state=LEA_ENHANCING, target_id=int(rng.integers(n_tgt)), confidence=0.4)
            if rng.uniform() < 0.3 and n_tgt else LeaReport(state=LEA_IDLE) for _ in heads]
    targets = []
    for j in range(n_tgt):
        xy = (float(rng.uniform(x0 - 100, -x0 + 100)), float(rng.uniform(15, 300)))
        seen = tuple(sighting(h, xy, float(rng.uniform(0.2, 0.9))) for h in heads
                     if abs(math.remainder(math.atan2(xy[1] - h.mount_y, xy[0] - h.mount_x)
                                           - h.yaw, 2 * math.pi)) < h.hfov / 2)
        known = not (seen and rng.uniform() < unknown)
        targets.append(GlobalTarget(
            id=100 + j, class_name=('person', 'vehicle', 'bicycle')[j % 3], position_known=known,
            position=xy if known else (0.0, 0.0),
            velocity=(float(rng.normal()), float(rng.normal())) if known else (0.0, 0.0),
            sightings=seen, best_confidence=max((s.confidence for s in seen), default=0.3),
            enhanced=bool(rng.uniform() < 0.2), last_seen=0.0 if seen else -3.0))
    return planner_input(heads, leas), targets
