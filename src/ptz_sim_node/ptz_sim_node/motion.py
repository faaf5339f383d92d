"""How targets move: straight lines that bounce off the world bounds (a target with ``speed``
and ``heading`` only) or piecewise paths with turns and stops (a target with ``waypoints``).

A path is the loop start -> waypoint 1 -> ... -> waypoint n -> start -> ...: the target walks
each leg straight at its ``speed``, turns on the spot at a waypoint and waits there for the
waypoint's pause, then heads for the next one. Both kinds are integrated exactly (events inside
one ``dt`` are resolved in order), over arrays of any leading shape, so the single World and
BatchSim share this code as they share the view.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .scenario import TargetSpec

_MAX_EVENTS = 64    # arrivals and pause ends resolved inside one advance
_SCALAR_TARGETS = 16   # up to this many path targets (one World), a Python loop beats numpy


@dataclass
class PathArrays:
    """Loop points of T targets: ``points`` (..., T, K, 2) m (index 0 = start position),
    ``pause`` (..., T, K) s to wait on arrival, ``count`` (..., T) points in the loop
    (0 = no path: straight-line motion)."""
    points: np.ndarray
    pause: np.ndarray
    count: np.ndarray

    @staticmethod
    def from_specs(targets: Sequence[TargetSpec], pad_to: int = 0) -> 'PathArrays':
        T = max(len(targets), pad_to)
        K = max([1] + [1 + len(t.waypoints) for t in targets])
        a = PathArrays(points=np.zeros((T, K, 2)), pause=np.zeros((T, K)),
                       count=np.zeros(T, dtype=np.int64))
        for i, t in enumerate(targets):
            if t.waypoints:
                a.count[i] = 1 + len(t.waypoints)
                a.points[i, 0] = t.position
                for k, (x, y, p) in enumerate(t.waypoints, 1):
                    a.points[i, k] = (x, y)
                    a.pause[i, k] = p
        return a

    @staticmethod
    def stack(items: Sequence['PathArrays']) -> 'PathArrays':
        K = max(a.points.shape[-2] for a in items)
        pad = lambda x, axis_len: np.pad(x, [(0, 0)] * (x.ndim - axis_len) + [(0, K - x.shape[x.ndim - axis_len])] + [(0, 0)] * (axis_len - 1))
        return PathArrays(points=np.stack([pad(a.points, 2) for a in items]),
                          pause=np.stack([pad(a.pause, 1) for a in items]),
                          count=np.stack([a.count for a in items]))

    @property
    def any(self) -> bool:
        return bool(np.any(self.count > 0))


@dataclass
class PathState:
    """Where each path target is on its loop: heading for ``points[leg]``, ``wait`` s of pause left."""
    leg: np.ndarray
    wait: np.ndarray

    @staticmethod
    def start(paths: PathArrays) -> 'PathState':
        return PathState(leg=np.where(paths.count > 0, 1, 0), wait=np.zeros(paths.count.shape))


def initial_velocity(xy, heading, speed, paths: PathArrays):
    """(velocity (..., T, 2), heading (..., T)) at the start: path targets face their first leg."""
    heading = np.array(heading, dtype=np.float64)
    on = paths.count > 0
    if np.any(on):
        d = paths.points[..., 1, :] - xy
        heading = np.where(on & (np.hypot(d[..., 0], d[..., 1]) > 0), np.arctan2(d[..., 1], d[..., 0]), heading)
    return speed[..., None] * np.stack([np.cos(heading), np.sin(heading)], -1), heading


def move_paths(xy, vel, heading, speed, paths: PathArrays, state: PathState, dt) -> None:
    """Advance path targets by ``dt`` (scalar, or broadcastable to (..., T)) in place: walk,
    arrive, wait. Targets without a path, or with speed 0 (frozen), are left alone."""
    on = (paths.count > 0) & (speed > 0)
    if not np.any(on):
        return
    if on.ndim == 1 and np.ndim(dt) == 0 and np.count_nonzero(on) <= _SCALAR_TARGETS:
        for i in np.flatnonzero(on).tolist():
            _move_one(xy, vel, heading, float(speed[i]), paths, state, i, float(dt))
        return
    left = np.where(on, np.broadcast_to(np.asarray(dt, dtype=np.float64), on.shape), 0.0)
    sp = np.where(on, speed, 1.0)
    count = np.maximum(paths.count, 1)
    for _ in range(_MAX_EVENTS):
        act = left > 0
        if not act.any():
            break
        waiting = act & (state.wait > 0)
        tw = np.minimum(state.wait, left)
        state.wait = np.where(waiting, state.wait - tw, state.wait)
        left = np.where(waiting, left - tw, left)
        walking = act & ~waiting
        goal = np.take_along_axis(paths.points, state.leg[..., None, None], -2)[..., 0, :]
        d = goal - xy
        dist = np.hypot(d[..., 0], d[..., 1])
        t_arrive = dist / sp
        tm = np.minimum(t_arrive, left)
        with np.errstate(divide='ignore', invalid='ignore'):
            unit = np.where(dist[..., None] > 0, d / dist[..., None], 0.0)
        arrived = walking & (t_arrive <= left)
        xy[...] = np.where(walking[..., None], np.where(arrived[..., None], goal, xy + unit * (sp * tm)[..., None]), xy)
        left = np.where(walking, left - tm, left)
        pause = np.take_along_axis(paths.pause, state.leg[..., None], -1)[..., 0]
        state.wait = np.where(arrived, pause, state.wait)
        state.leg = np.where(arrived, (state.leg + 1) % count, state.leg)
    # Face the current leg; stand still while waiting.
    goal = np.take_along_axis(paths.points, state.leg[..., None, None], -2)[..., 0, :]
    d = goal - xy
    dist = np.hypot(d[..., 0], d[..., 1])
    heading[...] = np.where(on & (dist > 0), np.arctan2(d[..., 1], d[..., 0]), heading)
    going = on & (state.wait <= 0)
    v = speed[..., None] * np.stack([np.cos(heading), np.sin(heading)], -1)
    vel[...] = np.where(on[..., None], np.where(going[..., None], v, 0.0), vel)


def _move_one(xy, vel, heading, sp, paths: PathArrays, state: PathState, i: int, dt: float) -> None:
    """``move_paths`` for one target of a single world, as scalars (the same events in order)."""
    x, y = float(xy[i, 0]), float(xy[i, 1])
    leg, wait, n = int(state.leg[i]), float(state.wait[i]), int(paths.count[i])
    pts, pause = paths.points[i].tolist(), paths.pause[i].tolist()
    left = dt
    for _ in range(_MAX_EVENTS):
        if left <= 0:
            break
        if wait > 0:
            tw = min(wait, left)
            wait -= tw
            left -= tw
            continue
        gx, gy = pts[leg]
        dx, dy = gx - x, gy - y
        dist = math.hypot(dx, dy)
        t_arrive = dist / sp
        if t_arrive <= left:
            x, y = gx, gy
            left -= t_arrive
            wait = pause[leg]
            leg = (leg + 1) % n
        else:
            x, y = x + dx / dist * sp * left, y + dy / dist * sp * left
            left = 0.0
    gx, gy = pts[leg]
    if gx != x or gy != y:
        heading[i] = math.atan2(gy - y, gx - x)
    xy[i, 0], xy[i, 1] = x, y
    state.leg[i], state.wait[i] = leg, wait
    v = sp if wait <= 0 else 0.0
    vel[i, 0], vel[i, 1] = v * math.cos(heading[i]), v * math.sin(heading[i])


def move_straight(xy: np.ndarray, vel: np.ndarray, heading: np.ndarray, bounds: np.ndarray, dt,
                  mask=None) -> None:
    """Straight-line motion with specular bounces off the world bounds, in place.
    ``bounds`` (..., 4) = xmin, ymin, xmax, ymax; ``dt`` scalar or broadcastable to (..., T, 2);
    ``mask`` (..., T): only these targets (the others follow paths)."""
    v = vel if mask is None else np.where(mask[..., None], vel, 0.0)
    xy += v * dt
    lo, hi = bounds[..., None, 0:2], bounds[..., None, 2:4]
    below, above = xy < lo, xy > hi
    bounced = below | above
    if mask is not None:
        bounced &= mask[..., None]
    if np.any(bounced):
        xy[...] = np.where(bounced & below, 2 * lo - xy, np.where(bounced & above, 2 * hi - xy, xy))
        xy[...] = np.where(bounced, np.clip(xy, lo, hi), xy)
        vel[...] = np.where(bounced, -vel, vel)
        moving = np.any(bounced, axis=-1)
        heading[...] = np.where(moving, np.arctan2(vel[..., 1], vel[..., 0]), heading)
