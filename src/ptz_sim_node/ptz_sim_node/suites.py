"""Seeded scenario suites: the paper's base set, its complex set, and larger layouts for scale.

Every scenario is drawn from its own generator seeded by (seed, suite, index), so scenario 17
of a suite does not depend on how many others were drawn, and another seed gives a fresh,
unseen set with the same statistics.

Layout (all suites): cameras on 6 m poles along a border line (y = 0), 150 m apart, mounted
facing the field (+y), each starting wide (zoom 1) with a random pan within +-20 deg of its
mount heading and a slight down-tilt. Each target is placed in the starting wide view of a
randomly chosen camera, 35-200 m from it and at least 4 deg inside the view edge, so that the
task starts from "seen but not confident": wide-view scores of 0.3-0.85 that the LEA has to
raise past 0.9 by centring and zooming (see the README for the measured statistics).

- base: 3 cameras, 2/3/4 targets (indices 0-49, 50-99, 100-149), static, no occluders, clear air.
- complex: 3 cameras, 2/3/4 targets (0-33, 34-66, 67-99), 70 % of them moving on piecewise
  paths with turns and stops (people 0.5-2 m/s, vehicles 3-15 m/s; 2-4 waypoints, each a
  40 % chance of a 1-6 s stop), 5-12 occluders (trees, rocks, buildings), meteorological
  visibility 2-20 km.
- scale: 8/16/32 cameras (indices 0-9, 10-19, 20-29) with twice as many targets, static,
  no occluders.
- dispatch: 3-8 cameras of different reach (indices 0-9 have 3, 10-19 have 4, ... 50-59 have
  8), 1.5x as many targets, none in the start view of a camera that can enhance it, some
  arriving during the episode: the planner decides the outcome (``dispatch.py``; its layout
  differs from the one above).
"""
from __future__ import annotations

import colorsys
import math

import numpy as np

from . import dispatch
from .scenario import (CLASS_SIZES, DEG, NUM_TEXTURES, Appearance, CameraSpec, OccluderSpec,
                       Scenario, ScenarioError, TargetSpec)

SIZES = {'base': 150, 'complex': 100, 'scale': 30, 'dispatch': dispatch.SIZE}
_CODES = {'base': 1, 'complex': 2, 'scale': 3, 'dispatch': 4}
SPACING = 150.0          # m between poles
RANGE = (35.0, 200.0)    # m, ground distance of a target from the camera that starts seeing it
EDGE_MARGIN = 4 * DEG    # rad, keep targets this far inside the starting wide view
VISIBILITY_KM = (2.0, 20.0)   # km, complex suite haze range (log-uniform)
SPEEDS = {'person': (0.5, 2.0), 'vehicle': (3.0, 15.0)}      # m/s, walking to jogging; town traffic
LEG = {'person': (8.0, 40.0), 'vehicle': (30.0, 120.0)}      # m between waypoints
WAYPOINTS = (2, 4)       # waypoints per moving target (the loop returns to the start)
STOP_CHANCE, STOP_S = 0.4, (1.0, 6.0)   # a stop at a waypoint, and how long
DEPTH = 320.0            # m, world bounds beyond the border line


def generate(suite: str, seed: int, index: int) -> Scenario:
    if suite not in SIZES:
        raise ScenarioError(f'suite: {suite!r} is not one of {list(SIZES)}')
    if not 0 <= index < SIZES[suite]:
        raise ScenarioError(f'index: {index} out of range 0..{SIZES[suite] - 1} for suite {suite!r}')
    if seed < 0:
        raise ScenarioError(f'seed: must be >= 0 (got {seed})')
    rng = np.random.default_rng([int(seed), _CODES[suite], int(index)])
    if suite == 'base':
        return _draw(rng, f'base-s{seed}-{index:03d}', 3, 2 + index // 50, moving=False, occluders=False)
    if suite == 'complex':
        return _draw(rng, f'complex-s{seed}-{index:03d}', 3, 2 + (index * 3) // 100, moving=True,
                     occluders=True)
    if suite == 'dispatch':
        return dispatch.draw(rng, f'dispatch-s{seed}-{index:03d}', dispatch.num_cameras(index), _palette)
    ncam = (8, 16, 32)[index // 10]
    return _draw(rng, f'scale-s{seed}-{index:03d}', ncam, 2 * ncam, moving=False, occluders=False)


def suite(name: str, seed: int = 0) -> list[Scenario]:
    if name not in SIZES:
        raise ScenarioError(f'suite: {name!r} is not one of {list(SIZES)}')
    return [generate(name, seed, i) for i in range(SIZES[name])]


def _cameras(rng, n: int) -> list[CameraSpec]:
    x0 = -SPACING * (n - 1) / 2
    # Height, zoom (wide) and the rest of the head: the paper's camera (CameraSpec defaults).
    return [CameraSpec(id=f'cam{i}', position=(x0 + SPACING * i, 0.0),
                       mount_yaw=90 * DEG, pan=round(float(rng.uniform(-20, 20) * DEG), 6),
                       tilt=round(float(rng.uniform(-4, -1) * DEG), 6))
            for i in range(n)]


def _visibility(rng) -> float:
    """Meteorological visibility of a complex scene, km: log-uniform over VISIBILITY_KM, from
    haze (2 km) to clear air (20 km) - what a surveillance camera meets on most days."""
    lo, hi = VISIBILITY_KM
    return round(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))), 3)


def _path(rng, start, heading, cls, bounds) -> tuple:
    """Waypoints of a moving target: legs of LEG m, each turning 20-150 deg left or right, inside
    the field (the band in front of the poles), with a stop at some of them."""
    out, (x, y) = [], start
    for _ in range(int(rng.integers(WAYPOINTS[0], WAYPOINTS[1] + 1))):
        for _ in range(100):
            h = heading + (rng.choice([-1.0, 1.0]) * rng.uniform(20, 150) * DEG if out else 0.0)
            leg = rng.uniform(*LEG[cls])
            nx, ny = x + leg * math.cos(h), y + leg * math.sin(h)
            if bounds[0] + 5 < nx < bounds[2] - 5 and 20.0 < ny < bounds[3] - 5:
                break
            heading = float(rng.uniform(-math.pi, math.pi))
        else:
            nx, ny = x, min(max(y, 20.0), bounds[3] - 5)   # no room: a short step in place
        pause = float(rng.uniform(*STOP_S)) if rng.uniform() < STOP_CHANCE else 0.0
        out.append((round(nx, 3), round(ny, 3), round(pause, 3)))
        x, y, heading = nx, ny, h
    return tuple(out)


def _palette(rng, n: int) -> list[Appearance]:
    """Colours spread around the hue circle (random rotation) and random textures, so that
    targets of one scenario are told apart by colour histograms."""
    base = rng.uniform(0, 1)
    hues = (base + np.arange(n) / max(n, 1) + rng.uniform(-0.25, 0.25, n) / max(n, 1)) % 1.0
    out = []
    for h in rng.permutation(hues):
        s, v = rng.uniform(0.55, 0.95), rng.uniform(0.55, 0.95)
        r, g, b = colorsys.hsv_to_rgb(float(h), float(s), float(v))
        out.append(Appearance(color=(int(r * 255), int(g * 255), int(b * 255)),
                              texture=int(rng.integers(NUM_TEXTURES))))
    return out


def _draw(rng, name: str, ncam: int, ntgt: int, moving: bool, occluders: bool) -> Scenario:
    cams = _cameras(rng, ncam)
    half = SPACING * (ncam - 1) / 2 + 250.0
    bounds = (-half, -20.0, half, DEPTH)
    hfov = cams[0].hfov_wide
    apps = _palette(rng, ntgt)
    targets: list[TargetSpec] = []
    for k in range(ntgt):
        for _ in range(1000):
            cam = cams[int(rng.integers(ncam))]
            yaw = cam.mount_yaw + cam.pan + rng.uniform(-1, 1) * (hfov / 2 - EDGE_MARGIN)
            d = rng.uniform(*RANGE)
            x = cam.position[0] + d * math.cos(yaw)
            y = cam.position[1] + d * math.sin(yaw)
            if not (bounds[0] + 5 < x < bounds[2] - 5 and 5 < y < bounds[3] - 5):
                continue
            if all(math.hypot(x - t.position[0], y - t.position[1]) > 6.0 for t in targets):
                break
        else:
            raise RuntimeError(f'{name}: could not place target {k}')
        cls = 'person' if rng.uniform() < 0.6 else 'vehicle'
        heading = float(rng.uniform(-math.pi, math.pi))
        speed, waypoints = 0.0, ()
        if moving and rng.uniform() < 0.7:
            speed = float(rng.uniform(*SPEEDS[cls]))
            waypoints = _path(rng, (x, y), heading, cls, bounds)
            heading = math.atan2(waypoints[0][1] - y, waypoints[0][0] - x)
        l, w, h = CLASS_SIZES[cls]
        scale = rng.uniform(0.9, 1.1)
        targets.append(TargetSpec(
            id=k, class_name=cls, position=(round(x, 3), round(y, 3)), heading=round(heading, 6),
            speed=round(speed, 3), size=(round(l * scale, 3), round(w * scale, 3), round(h * scale, 3)),
            difficulty=round(float(rng.uniform(0, 1)), 3), appearance=apps[k], waypoints=waypoints))
    occs: list[OccluderSpec] = []
    if occluders:
        for _ in range(int(rng.integers(5, 13))):
            for _ in range(200):
                cam = cams[int(rng.integers(ncam))]
                yaw = cam.mount_yaw + rng.uniform(-50, 50) * DEG
                d = rng.uniform(15.0, 230.0)
                x = cam.position[0] + d * math.cos(yaw)
                y = cam.position[1] + d * math.sin(yaw)
                far_t = all(math.hypot(x - t.position[0], y - t.position[1]) > 12.0 for t in targets)
                far_c = all(math.hypot(x - c.position[0], y - c.position[1]) > 12.0 for c in cams)
                if far_t and far_c and bounds[1] < y < bounds[3]:
                    break
            else:
                continue
            kind = rng.choice(['tree', 'tree', 'tree', 'rock', 'building'])
            if kind == 'building':
                occs.append(OccluderSpec(kind='building', position=(round(x, 3), round(y, 3)),
                                         height=round(float(rng.uniform(4, 9)), 3),
                                         size=(round(float(rng.uniform(8, 18)), 3), round(float(rng.uniform(5, 10)), 3)),
                                         yaw=round(float(rng.uniform(-math.pi, math.pi)), 6)))
            elif kind == 'tree':
                occs.append(OccluderSpec(kind='tree', position=(round(x, 3), round(y, 3)),
                                         height=round(float(rng.uniform(5, 12)), 3),
                                         radius=round(float(rng.uniform(1.5, 4.0)), 3)))
            else:
                occs.append(OccluderSpec(kind='rock', position=(round(x, 3), round(y, 3)),
                                         height=round(float(rng.uniform(1.0, 2.5)), 3),
                                         radius=round(float(rng.uniform(1.0, 3.0)), 3)))
    return Scenario(name=name, cameras=tuple(cams), targets=tuple(targets), occluders=tuple(occs),
                    visibility_km=_visibility(rng) if occluders else math.inf,
                    bounds=bounds, dt=0.1,
                    description=f'{ncam} cameras, {ntgt} targets, '
                                f'{"moving" if moving else "static"}, {len(occs)} occluders')
