"""Many worlds stepped at once in numpy arrays, for training and evaluation.

``BatchSim`` holds N worlds of C cameras and up to T targets (worlds with fewer targets are
padded and masked) and runs the very same kinematics (:func:`ptz_common.kinematics.advance`),
view and confidence code (:func:`view.compute_view`) as :class:`world.World`, with no Python loop over
worlds; ``tests/sim/test_batch.py`` checks that the two agree. Commands are arrays: velocity
(rate fractions and durations per camera) or absolute targets. Frame noise is drawn when
``observe()`` is called, one block per call, AR(1) over the simulated time since the previous
call (as World's, ``ConfidenceParams.noise_correlation_time``); each call is one frame of the
success rule (``rule``), whose streaks and enhanced flags ``observe()`` returns.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ptz_common.angles import wrap_array
from ptz_common.kinematics import (AXIS_GOTO, AXIS_IDLE, AXIS_VELOCITY, HeadArrays,
                                   advance as advance_heads)

from ptz_common.head import HeadState
from ptz_common.optics import tan_half_hfov_loglinear
from ptz_common.success import DEFAULT_RULE, SuccessRule

from . import confidence as conf_model
from .geometry import CameraArrays, TargetArrays
from .occlusion import OccluderArrays, OcclusionCache
from .scenario import Scenario
from .motion import PathArrays, PathState, initial_velocity, move_paths, move_straight
from .view import View, compute_view, pair_geometry

_clip = getattr(np, '_core', np).umath.clip


class BatchSim:
    def __init__(self, scenarios: Sequence[Scenario], seed: int | None = None,
                 params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                 rule: SuccessRule = DEFAULT_RULE):
        self.success_rule = rule
        scenarios = list(scenarios)
        if not scenarios:
            raise ValueError('scenarios: need at least one')
        ncam = {len(s.cameras) for s in scenarios}
        if len(ncam) != 1:
            raise ValueError(f'scenarios: all must have the same number of cameras (got {sorted(ncam)})')
        self.scenarios = scenarios
        self.params = params
        self.N, self.C = len(scenarios), ncam.pop()
        self.T = max(1, max(len(s.targets) for s in scenarios))
        self.cam = CameraArrays.stack([CameraArrays.from_specs(s.cameras) for s in scenarios])
        N, T = self.N, self.T
        self.mask = np.zeros((N, T), dtype=bool)
        size = np.ones((N, T, 3))
        diff = np.zeros((N, T))
        speed = np.zeros((N, T))
        veh = np.zeros((N, T), dtype=bool)
        self._xy0 = np.zeros((N, T, 2))
        self._heading0 = np.zeros((N, T))
        for n, s in enumerate(scenarios):
            k = len(s.targets)
            self.mask[n, :k] = True
            if k:
                ta = TargetArrays.from_specs(s.targets)
                size[n, :k], diff[n, :k], speed[n, :k], veh[n, :k] = ta.size, ta.difficulty, ta.speed, ta.is_vehicle
                self._xy0[n, :k] = [t.position for t in s.targets]
                self._heading0[n, :k] = [t.heading for t in s.targets]
            # Padding targets sit on the first pole's foot, behind every camera's near plane.
            self._xy0[n, k:] = s.cameras[0].position
        self.tgt = TargetArrays(size=size, difficulty=diff, speed=speed, is_vehicle=veh)
        kmax = max(len(s.occluders) for s in scenarios)
        self.occ = OccluderArrays.stack([OccluderArrays.from_specs(s.occluders, pad_to=kmax) for s in scenarios])
        self._occ_cache = OcclusionCache(self.cam.position, self.occ)   # poles and occluders are static
        self.bounds = np.asarray([s.bounds for s in scenarios], dtype=np.float64)
        self.paths = PathArrays.stack([PathArrays.from_specs(s.targets, pad_to=T) for s in scenarios])
        self._straight = self.paths.count == 0
        self.visibility_km = np.asarray([s.visibility_km for s in scenarios], dtype=np.float64)[:, None, None]
        self._head0 = np.asarray([[[c.pan, c.tilt, math.log(c.zoom)] for c in s.cameras] for s in scenarios])
        self._moving = bool(np.any(speed > 0))
        self._accel = None if np.all(np.isinf(self.cam.accel)) else self.cam.accel
        self.rng = np.random.default_rng(seed)
        self.reset(seed)

    # ------------------------------------------------------------------ state

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.head = HeadArrays.at(self._head0)
        self.xy = self._xy0.copy()
        self.speed = self.tgt.speed.copy()
        self.vel, self.heading = initial_velocity(self.xy, self._heading0, self.speed, self.paths)
        self._path_state = PathState.start(self.paths)
        self.time = np.zeros(self.N)
        self.steps = 0
        self._geo = pair_geometry(self.cam, self.tgt, self.xy, self.heading)
        self._occluded = self._occ_cache.fraction(self.xy, self.heading, self.tgt.size)
        self._view = None
        self._noise = self.rng.standard_normal((self.N, self.C, self.T))
        self._noise_time = None          # sim time of the last observed frame (None: none yet)
        self.streak = np.zeros((self.N, self.C, self.T), dtype=np.int64)
        self.enhanced = np.zeros((self.N, self.T), dtype=bool)

    def command_velocity(self, rates: np.ndarray, durations, where=None) -> None:
        """Velocity-with-duration on every head: ``rates`` (N, C, 3) fractions of the head's
        maximum pan/tilt/zoom speed in [-1, 1], ``durations`` (N, C) s (or a scalar).
        ``where`` (N, C) bool: only those heads take the command, the others carry on (None:
        all)."""
        r = _clip(np.asarray(rates, dtype=np.float64), -1.0, 1.0) * self.cam.max_rate
        d = np.broadcast_to(np.asarray(durations, dtype=np.float64), (self.N, self.C))
        w = self._where(where)
        if not np.all(d[w] > 0):
            raise ValueError('durations: must be > 0 s')
        moving = r != 0
        self._set(w, mode=np.where(moving, AXIS_VELOCITY, AXIS_IDLE).astype(np.int8), rate=r,
                  remaining=np.where(moving, d[..., None], 0.0))

    def command_absolute(self, pan, tilt, zoom, where=None) -> None:
        """Slew every head to (pan, tilt, zoom) (N, C) at full speed; pan is wrapped into
        [-pi, pi) and everything clamped to the limits, as World does. ``where`` as in
        ``command_velocity``."""
        target = np.stack(np.broadcast_arrays(wrap_array(pan), np.asarray(tilt, float),
                                              np.log(np.asarray(zoom, float))), -1)
        target = _clip(np.broadcast_to(target, (self.N, self.C, 3)), self.cam.lo, self.cam.hi)
        self._set(self._where(where), mode=np.full((self.N, self.C, 3), AXIS_GOTO, dtype=np.int8),
                  rate=self.cam.max_rate.copy(), target=target.copy(),
                  remaining=np.zeros((self.N, self.C, 3)))

    def stop(self, where=None) -> None:
        """Stop every head (``where``: those heads): axes brake at their acceleration (at once
        where it is infinite)."""
        self._set(self._where(where), mode=np.full((self.N, self.C, 3), AXIS_IDLE, dtype=np.int8),
                  remaining=np.zeros((self.N, self.C, 3)),
                  current=np.where(np.isinf(self.cam.accel), 0.0, self.head.current))

    def _where(self, where) -> np.ndarray:
        if where is None:
            return np.ones((self.N, self.C), dtype=bool)
        w = np.asarray(where, dtype=bool)
        if w.shape != (self.N, self.C):
            raise ValueError(f'where: shape must be ({self.N}, {self.C}), got {w.shape}')
        return w

    def _set(self, where: np.ndarray, **axes) -> None:
        """Set head arrays (N, C, 3) on the heads ``where`` says."""
        w = where[..., None]
        for name, value in axes.items():
            old = getattr(self.head, name)
            setattr(self.head, name, np.where(w, value, old).astype(old.dtype))
        self._view = None

    def head_state(self, n: int, c: int = 0) -> HeadState:
        """Head ``c`` of world ``n`` as a PtzState, as ``World.head_state`` builds it."""
        s = self.scenarios[n].cameras[c]
        pan, tilt, lz = self.head.pos[n, c].tolist()
        cur = self.head.current[n, c].tolist()
        th = float(tan_half_hfov_loglinear(self.cam.log_tan_wide[n, c], self.cam.log_tan_slope[n, c],
                                           lz, self.cam.lo[n, c, 2]))
        aspect = float(self.cam.sensor_h[n, c] / self.cam.sensor_w[n, c])
        return HeadState(pan=pan, tilt=tilt, zoom=math.exp(lz), pan_rate=cur[0], tilt_rate=cur[1],
                         zoom_rate=cur[2] / float(self.cam.max_rate[n, c, 2]),
                         hfov=2 * math.atan(th), vfov=2 * math.atan(th * aspect),
                         moving=any(x != 0 for x in cur), stamp=float(self.time[n]),
                         pan_min=s.pan_limits[0], pan_max=s.pan_limits[1], tilt_min=s.tilt_limits[0],
                         tilt_max=s.tilt_limits[1], zoom_min=s.zoom_limits[0], zoom_max=s.zoom_limits[1],
                         max_pan_rate=s.max_pan_rate, max_tilt_rate=s.max_tilt_rate,
                         mount_x=s.position[0], mount_y=s.position[1], mount_z=s.height,
                         mount_yaw=s.mount_yaw, camera_id=s.id)

    def advance(self, dt) -> None:
        """Move every world on by ``dt`` s (scalar, or (N,) per world)."""
        dt = np.asarray(dt, dtype=np.float64)
        if dt.ndim not in (0, 1) or (dt.ndim == 1 and dt.shape[0] != self.N) or not np.all(dt >= 0):
            raise ValueError(f'dt: must be a scalar or ({self.N},) array of seconds >= 0')
        dth = dt if dt.ndim == 0 else dt[:, None, None]
        if self._moving:
            n = max(1, int(math.ceil(float(dt.max()) / 0.5 - 1e-9)))
            if np.any(self._straight & (self.speed > 0)):
                for _ in range(n):
                    move_straight(self.xy, self.vel, self.heading, self.bounds, dth / n, self._straight)
            move_paths(self.xy, self.vel, self.heading, self.speed, self.paths, self._path_state,
                       dt if dt.ndim == 0 else dt[:, None])
            self._geo = pair_geometry(self.cam, self.tgt, self.xy, self.heading)
            # Only moving targets change their occlusion; the cache culls the occluders.
            self._occluded = self._occ_cache.fraction(self.xy, self.heading, self.tgt.size,
                                                      self._occluded, self.speed > 0)
        advance_heads(self.head, self.cam.lo, self.cam.hi, dth, self._accel)
        self.time = self.time + dt
        self.steps += 1
        self._view = None

    def step(self, actions: np.ndarray) -> dict:
        """One low-level action per camera, (N, C, 4) = (pan, tilt, zoom rate fractions, duration);
        each world advances by its longest duration. Returns ``observe()``."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.N, self.C, 4):
            raise ValueError(f'actions: shape must be ({self.N}, {self.C}, 4), got {a.shape}')
        self.command_velocity(a[..., :3], a[..., 3])
        self.advance(a[..., 3].max(axis=1))
        return self.observe()

    # ------------------------------------------------------------------ observation

    def view(self) -> View:
        if self._view is None:
            v = compute_view(self.cam, self.head, self.tgt, self._geo, self.vel, self._occluded,
                             self.visibility_km, self.params)
            m = self.mask[:, None, :]
            v.in_view &= m
            v.expected = np.where(m, v.expected, 0.0)
            self._view = v
        return self._view

    def expected_confidence(self) -> np.ndarray:
        """(N, C, T) noise-free confidence, 0 out of view and for padding."""
        return self.view().expected

    def head_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pan, tilt, zoom), each (N, C)."""
        p = self.head.pos
        return p[..., 0].copy(), p[..., 1].copy(), np.exp(p[..., 2])

    def observe(self) -> dict:
        """One noisy frame for every camera of every world, arrays (N, C, T): ``detected`` (bool),
        ``confidence`` (noisy, 0 if missed), ``expected``, ``x_offset``, ``y_offset``,
        ``area_ratio``, ``truncated``, ``streak`` (the success rule's, per pair), plus ``pan``,
        ``tilt``, ``zoom`` (N, C) and ``enhanced`` (N, T): the rule held on some camera."""
        v, p = self.view(), self.params
        normal = self.rng.standard_normal(v.expected.shape)
        if self._noise_time is not None:
            dt = (self.time - self._noise_time)[:, None, None]
            self._noise = conf_model.ar1_noise(self._noise, normal, dt, p.noise_correlation_time)
        self._noise_time = self.time.copy()
        score = conf_model.noisy_confidence(v.expected, self._noise, p)
        detected = v.in_view & (score >= p.detect_threshold)
        observed = np.where(detected, score, 0.0)
        self.streak = self.success_rule.update(self.streak, observed)
        self.enhanced |= self.success_rule.confirmed(self.streak).any(axis=1)
        pan, tilt, zoom = self.head_positions()
        return {'detected': detected, 'confidence': observed, 'streak': self.streak,
                'enhanced': self.enhanced,
                'expected': v.expected, 'x_offset': np.where(detected, v.x_off, 0.0),
                'y_offset': np.where(detected, v.y_off, 0.0), 'area_ratio': np.where(detected, v.area, 0.0),
                'truncated': detected & v.truncated, 'pan': pan, 'tilt': tilt, 'zoom': zoom}
