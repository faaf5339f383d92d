"""Gymnasium environments on the simulated world.

``SingleCameraEnv`` is the LEA's training ground: one camera (its world holds only that one of the
scenario's cameras), one *focus* target (the task the
GPA would assign), a low-level action ``Box(4)`` = (pan rate, tilt rate, zoom rate as fractions
of the head's maximum in [-1, 1], duration s in [d_min, d_max]) executed as a
velocity-with-duration PtzCommand. The world advances by the duration plus ``settle_time``
(0.2 s, the LEA node's) and the observation is that one frame, the one the LEA would use: a head
with finite acceleration may still be braking (motion blur) and a lens that zoomed may still be
refocusing (defocus), as on a real camera.

The observation holds no truth: the env finds its target among the frame's detections as the
executor does (class and believed bearing, ``_associate``), starting from the assignment's
bearing at reset (the one truth an assignment stands for) and following its own sightings.
Truth serves the reward, the termination and the ``info`` entries marked as truth.

Observation (float32, ``OBS_FIELDS`` order):
    visible        1 if the env's association found its target in this frame, else 0
    x_offset       (cx - W/2) / W of its box, [-0.5, 0.5] (0 when not visible)
    y_offset       (cy - H/2) / H
    area_ratio     box area / image area, [0, 1]
    confidence     noisy detector score, [0, 1] (0 when not visible)
    truncated      1 if the box touches the image border
    pan            head pan / pi, [-1, 1]
    tilt           head tilt / (pi/2), [-1, 1]
    zoom           (ln zoom - ln zoom_min) / (ln zoom_max - ln zoom_min), [0, 1]
    x_trend        x_offset change since the last step (0 unless visible in both)
    y_trend        y_offset change
    bearing_error  wrap(believed world bearing of the target - optical-axis yaw) / pi, [-1, 1]:
                   the assignment's bearing until the target is seen, then its last sighting's
                   ray (stale once it moves out of view, as the executor's is)
    elevation_error (believed elevation - tilt) / (pi/2), [-1, 1]

``MultiCameraEnv`` is the GPA-level env: all cameras at once, per-camera actions (or
HeadCommands); its observation is laid out by each camera's own detections (left to right),
never by true target, and ``info`` carries the detections with rays.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ptz_common import defaults as D
from ptz_common.angles import wrap
from ptz_common.command import HeadCommand
from ptz_common.detection import Detection
from ptz_common.success import SuccessRule
from ptz_sim_node import confidence as conf_model
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.world import World

OBS_FIELDS = ('visible', 'x_offset', 'y_offset', 'area_ratio', 'confidence', 'truncated', 'pan',
              'tilt', 'zoom', 'x_trend', 'y_trend', 'bearing_error', 'elevation_error')
OBS_INDEX = {name: i for i, name in enumerate(OBS_FIELDS)}
_LOW = np.array([0, -0.5, -0.5, 0, 0, 0, -1, -1, 0, -1, -1, -1, -1], dtype=np.float32)
_HIGH = np.array([1, 0.5, 0.5, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1], dtype=np.float32)

_clip = getattr(np, '_core', np).umath.clip
SETTLE_TIME = 0.2   # s, the LEA node's wait after a move before it uses a frame (its settle_time)
GATE_MIN = math.radians(1.5)     # rad, smallest association gate around the believed bearing
GATE_DRIFT = math.radians(5.0)   # rad/s the gate grows while the target is not seen (it moves)
RewardFn = Callable[[dict, dict, np.ndarray], float]


def default_reward(prev: dict, info: dict, action: np.ndarray) -> float:
    """Confidence gain, a bonus for finishing, a small step cost, a penalty for losing the target:
    ``(c - c_prev) + 1[success] - 0.02 - 0.1 * 1[not visible]``. The LEA supplies its own."""
    r = info['confidence'] - prev['confidence'] - 0.02
    if info['success']:
        r += 1.0
    if not info['visible']:
        r -= 0.1
    return float(r)


class _Scenarios:
    """Where scenarios come from: a suite name (drawn fresh by index), one scenario, or a list."""

    def __init__(self, source, suite_seed: int):
        if isinstance(source, str):
            if source not in SIZES:
                raise ValueError(f'scenarios: {source!r} is not a suite ({list(SIZES)})')
            self.suite, self.n, self.items = source, SIZES[source], None
        elif isinstance(source, Scenario):
            self.suite, self.n, self.items = None, 1, [source]
        else:
            self.items = list(source)
            if not self.items or not all(isinstance(s, Scenario) for s in self.items):
                raise ValueError('scenarios: must be a suite name, a Scenario or a non-empty list of them')
            self.suite, self.n = None, len(self.items)
        self.suite_seed = suite_seed
        self._cache: dict[int, Scenario] = {}

    def get(self, i: int) -> Scenario:
        if self.items is not None:
            return self.items[i]
        if i not in self._cache:
            self._cache[i] = generate(self.suite, self.suite_seed, i)
        return self._cache[i]

    def all(self):
        return [self.get(i) for i in range(self.n)]


class SingleCameraEnv(gym.Env):
    """One camera enhancing one focus target. See the module docstring for spaces and fields.

    reset(options=...) keys: ``scenario`` (a Scenario or an index), ``camera`` (index or id),
    ``focus`` ("in_view": a target the camera detects below success_threshold - the default;
    "out_of_view": one outside this camera's view that the head can turn to; "any"),
    ``focus_id`` (a specific target id)."""

    metadata = {'render_modes': ['rgb_array'], 'render_fps': 5}

    def __init__(self, scenarios='base', suite_seed: int = 0, camera=None,
                 reward_fn: RewardFn | None = None, max_steps: int = 30,
                 duration_range: tuple[float, float] = (0.2, 2.0), focus: str = 'in_view',
                 success_threshold: float = 0.9, terminate_on: str = 'observed',
                 params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                 render_mode: str | None = None, render_size: tuple[int, int] = D.IMAGE_SIZE,
                 rule: SuccessRule | None = None, settle_time: float = SETTLE_TIME):
        """``rule``: the success rule that ends an episode (default: ``SuccessRule`` with
        ``success_threshold`` as its threshold and its 3 confirm frames). ``settle_time``: s after
        an action's duration at which its frame is taken (the LEA node waits as long)."""
        if not (math.isfinite(settle_time) and settle_time >= 0):
            raise ValueError(f'settle_time: must be a finite number >= 0 s (got {settle_time})')
        self.settle_time = float(settle_time)
        if terminate_on not in ('observed', 'expected'):
            raise ValueError(f'terminate_on: {terminate_on!r} must be "observed" or "expected"')
        if focus not in ('in_view', 'out_of_view', 'any'):
            raise ValueError(f'focus: {focus!r} must be "in_view", "out_of_view" or "any"')
        if not 0 < duration_range[0] < duration_range[1]:
            raise ValueError(f'duration_range: {duration_range} must be 0 < d_min < d_max')
        if render_mode not in (None, 'rgb_array'):
            raise ValueError(f'render_mode: {render_mode!r} (only "rgb_array")')
        self.source = _Scenarios(scenarios, suite_seed)
        self.camera = camera
        self.reward_fn = reward_fn or default_reward
        self.max_steps = int(max_steps)
        self.d_min, self.d_max = map(float, duration_range)
        self.focus_mode = focus
        self.rule = rule if rule is not None else SuccessRule(success_threshold=float(success_threshold))
        self.success_threshold = self.rule.success_threshold
        self.terminate_on = terminate_on
        self.params = params
        self.render_mode = render_mode
        self.render_size = render_size
        self.action_space = spaces.Box(np.array([-1, -1, -1, self.d_min], dtype=np.float32),
                                       np.array([1, 1, 1, self.d_max], dtype=np.float32), dtype=np.float32)
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float32)
        self.world: World | None = None
        self.cam = 0                    # index in self.world, which holds only the driven camera
        self.camera_index, self.camera_id = 0, ""   # that camera in the scenario
        self.focus_id = -1

    # ------------------------------------------------------------------ gymnasium API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        focus = options.get('focus', self.focus_mode)
        for attempt in range(50):
            scen = options.get('scenario')
            if isinstance(scen, Scenario):
                scenario = scen
            else:
                idx = int(scen) if scen is not None else int(self.np_random.integers(self.source.n))
                scenario = self.source.get(idx)
            world_seed = int(self.np_random.integers(2 ** 31))
            world = World(scenario, seed=world_seed, params=self.params, rule=self.rule)
            choice = self._choose(world, options.get('camera', self.camera), focus, options.get('focus_id'))
            if choice is not None:
                break
            if isinstance(scen, Scenario) or scen is not None or options.get('focus_id') is not None:
                raise ValueError(f'reset: no {focus} focus target in scenario {scenario.name} '
                                 f'for camera {options.get("camera", self.camera)}')
        else:
            raise RuntimeError(f'reset: no scenario offered a {focus} focus target in 50 draws')
        cam, self.focus_id = choice
        # The env simulates only the camera it drives: the others neither see for it nor change
        # what it sees, and simulating them would cost two thirds of every step.
        self.camera_index, self.camera_id = cam, world.camera_ids[cam]
        if world.num_cameras > 1:
            world = World(dataclasses.replace(world.scenario, cameras=(world.scenario.cameras[cam],)),
                          seed=world_seed, params=self.params, rule=self.rule)
            cam = 0
        self.world, self.cam = world, cam
        self._focus_index = world.target_ids.index(self.focus_id)
        # The task as the GPA would assign it: class and world bearing of the target now (the
        # planner's fused estimate; taken from truth here because this env stands in for it).
        # Everything after reset is the executor's own: it re-estimates from its detections.
        ti = self._focus_index
        self._focus_class = world.scenario.targets[ti].class_name
        self._assigned = world.bearing_to(self.cam, (float(world.xy[ti, 0]), float(world.xy[ti, 1]),
                                                     0.5 * float(world.tgt.size[ti, 2])))
        self._est_bearing, self._est_elevation = self._assigned
        self._est_time, self._gate_size = world.time, 0.0
        self.steps = 0
        self._prev_xy = None
        obs, info = self._observe()
        self._last_info = info
        return obs, info

    def step(self, action):
        if self.world is None:
            raise RuntimeError('step() before reset()')
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (4,) or not np.all(np.isfinite(a)):
            raise ValueError(f'action: must be 4 finite numbers (pan, tilt, zoom rate fractions, duration); got {action!r}')
        a = _clip(a, self.action_space.low, self.action_space.high)
        w, c = self.world, self.cam
        duration = float(a[3])
        pan, tilt, zoom = a[:3].tolist()
        mx = w.cam.max_rate[c]
        w.velocity(c, pan * float(mx[0]), tilt * float(mx[1]), zoom, duration)
        # One frame, taken when the LEA would take it: settle_time after the move's deadline.
        w.advance(duration + self.settle_time)
        self.steps += 1
        obs, info = self._observe()
        reward = float(self.reward_fn(self._last_info, info, a))
        self._last_info = info
        terminated = bool(info['success'])
        truncated = bool(not terminated and self.steps >= self.max_steps)
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode != 'rgb_array' or self.world is None:
            return None
        from ptz_sim_node.render import render
        return render(self.world, self.cam, *self.render_size)

    # ------------------------------------------------------------------ internals

    def _choose(self, world: World, camera, focus: str, focus_id):
        vis = world.visible_matrix()
        exp = world.view().expected
        cams = [world.camera_index(camera)] if camera is not None else list(range(world.num_cameras))
        if focus_id is not None:
            if focus_id not in world.target_ids:
                raise ValueError(f'focus_id: {focus_id} is not a target of {world.scenario.name}')
            t = world.target_ids.index(focus_id)
            pairs = [(c, t) for c in cams]
            if focus == 'in_view':
                pairs = [(c, t) for c, t in pairs if vis[c, t]] or pairs
        elif focus == 'in_view':
            pairs = [(c, t) for c in cams for t in range(world.num_targets)
                     if vis[c, t] and exp[c, t] < self.success_threshold]
        elif focus == 'out_of_view':
            pairs = [(c, t) for c in cams for t in range(world.num_targets)
                     if not world.view().in_view[c, t] and self._reachable(world, c, t)]
        else:
            pairs = [(c, t) for c in cams for t in range(world.num_targets)]
        if not pairs:
            return None
        c, t = pairs[int(self.np_random.integers(len(pairs)))]
        return c, world.target_ids[t]

    @staticmethod
    def _reachable(world: World, c: int, t: int) -> bool:
        pan, tilt = world.pan_tilt_towards(c, world.target_center(world.target_ids[t]))
        lo, hi = world.cam.lo[c], world.cam.hi[c]
        return bool(lo[0] <= pan <= hi[0] and lo[1] <= tilt <= hi[1])

    def _observe(self):
        w, c = self.world, self.cam
        sim_dets = w.detections(c)
        # What the executor gets: the frame's detections with their rays (as sim_node publishes
        # them); truth_id is carried for metrics only and never read below.
        dets = w.detections_with_rays(c)
        det = self._associate(dets)
        # The pose straight from the head arrays: this runs every step, and a full HeadState
        # (world.head_state) costs as much as the rest of the observation's bookkeeping.
        pan, tilt, log_zoom = w.head.pos[c].tolist()
        axis_yaw = float(w.cam.mount_yaw[c]) + pan
        lo, hi = w.cam.lo[c], w.cam.hi[c]
        obs = np.zeros(len(OBS_FIELDS), dtype=np.float32)
        if det is not None:
            obs[0:6] = (1.0, det.x_offset, det.y_offset, det.area_ratio, det.confidence, float(det.truncated))
            if self._prev_xy is not None:
                obs[9] = det.x_offset - self._prev_xy[0]
                obs[10] = det.y_offset - self._prev_xy[1]
            self._prev_xy = (det.x_offset, det.y_offset)
        else:
            self._prev_xy = None
        obs[6] = pan / math.pi
        obs[7] = tilt / (math.pi / 2)
        obs[8] = (log_zoom - lo[2]) / max(hi[2] - lo[2], 1e-9)
        # The bearing the executor believes in: the assignment's, then its last sighting's.
        obs[11] = wrap(self._est_bearing - axis_yaw) / math.pi
        obs[12] = (self._est_elevation - tilt) / (math.pi / 2)
        _clip(obs, _LOW, _HIGH, out=obs)
        # ---- truth below: reward, termination and info entries named truth_* / expected ----
        ti = self._focus_index
        bearing, elevation = w.bearing_to(c, (float(w.xy[ti, 0]), float(w.xy[ti, 1]), 0.5 * float(w.tgt.size[ti, 2])))
        expected = float(w.view().expected[c, ti])
        truth_det = next((d for d in sim_dets if d.truth_id == self.focus_id), None)
        conf = det.confidence if det is not None else 0.0
        # Termination: the world's success-rule streak of this camera on the focus target, on
        # observed scores ('observed') or on noise-free ones ('expected').
        streak = int(w.streaks(noise_free=self.terminate_on == 'expected')[c, ti])
        info = {
            'scenario': w.scenario.name, 'camera_index': self.camera_index, 'camera_id': self.camera_id,
            'focus_id': self.focus_id, 'detections': dets, 'focus_detection': det,
            'visible': det is not None, 'confidence': conf,
            'assigned_bearing': self._assigned[0], 'assigned_elevation': self._assigned[1],
            'estimated_bearing': self._est_bearing, 'estimated_elevation': self._est_elevation,
            'steps': self.steps, 'streak': streak, 'success': bool(self.rule.confirmed(streak)),
            # Truth: for rewards, metrics and tests only.
            'expected_confidence': expected, 'focus_bearing': bearing, 'focus_elevation': elevation,
            'sim_detections': sim_dets, 'truth_focus_detection': truth_det,
            'truth_visible': truth_det is not None,
        }
        return obs, info

    def _associate(self, dets: list) -> 'Detection | None':
        """The detection the executor would take for its target, from what it knows: the class
        and the bearing of the assignment or of its last sighting (the nearest ray of the same
        class inside a gate that grows with the time since that sighting, as the target may
        have moved). No truth: a look-alike close by can be taken instead."""
        best, best_d = None, math.inf
        t_since = self.world.time - self._est_time
        gate = max(self._gate_size, GATE_MIN) + GATE_DRIFT * t_since
        for d in dets:
            if d.class_name != self._focus_class or not d.has_ray:
                continue
            ang = math.hypot(wrap(d.bearing - self._est_bearing), d.elevation - self._est_elevation)
            if ang < gate and ang < best_d:
                best, best_d = d, ang
        if best is not None:
            self._est_bearing, self._est_elevation = best.bearing, best.elevation
            self._est_time = self.world.time
            # Angular size of the box: a far, small target is gated tighter than a near one.
            fx, fy = self.world.focal_lengths(self.cam)
            self._gate_size = 2.0 * math.atan(0.5 * math.hypot(best.width / fx, best.height / fy))
        return best


class MultiCameraEnv(gym.Env):
    """All cameras of a scenario at once, for the GPA and for joint evaluation.

    Observation (Dict): per camera, T detection slots (T = the most targets of a scenario),
    filled with that camera's detections of this frame ordered left to right - as gpa_node
    receives them, with no knowledge of which true target a box is:
        heads       (C, 3)  pan / pi, tilt / (pi/2), normalised ln zoom
        detected    (C, T)  1 where slot k of camera c holds a detection
        confidence  (C, T)  its noisy detector score (0 in empty slots)
        offsets     (C, T, 2) box centre offsets
        area        (C, T)  box area ratio
        bearing     (C, T)  world bearing of the box-centre ray / pi
    Action: Box(C, 4), one low-level action per camera (as SingleCameraEnv), or - outside the
    gymnasium checker - a list of HeadCommand / None (keep) per camera with ``command_dt``.
    The world advances by the longest duration. Reward: the paper's eq. 10 with lambda 0.5,
    ``0.5 * coverage + 0.5 * mean best score of the covered targets``; terminated when every
    target was enhanced (the success rule, ``world.enhanced()``), truncated after
    ``max_steps``. Reward and termination use truth (the world's metrics); observations do not."""

    metadata = {'render_modes': ['rgb_array'], 'render_fps': 5}

    def __init__(self, scenarios='base', suite_seed: int = 0, max_steps: int = 10,
                 duration_range: tuple[float, float] = (0.2, 2.0), command_dt: float = 1.0,
                 reward_fn: Callable[[World, dict], float] | None = None,
                 params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                 render_mode: str | None = None, render_size: tuple[int, int] = (320, 180),
                 rule: SuccessRule | None = None):
        self.rule = rule if rule is not None else SuccessRule()
        self.source = _Scenarios(scenarios, suite_seed)
        items = self.source.all() if self.source.n <= 200 else [self.source.get(0)]
        ncams = {len(s.cameras) for s in items}
        if len(ncams) != 1:
            raise ValueError(f'scenarios: all must have the same camera count (got {sorted(ncams)}); '
                             'use one MultiCameraEnv per layout')
        self.C = ncams.pop()
        self.T = max(len(s.targets) for s in items)
        self.max_steps = int(max_steps)
        self.d_min, self.d_max = map(float, duration_range)
        self.command_dt = float(command_dt)
        self.reward_fn = reward_fn
        self.params = params
        self.render_mode = render_mode
        self.render_size = render_size
        C, T = self.C, self.T
        self.action_space = spaces.Box(np.tile(np.array([-1, -1, -1, self.d_min], np.float32), (C, 1)),
                                       np.tile(np.array([1, 1, 1, self.d_max], np.float32), (C, 1)),
                                       dtype=np.float32)
        self.observation_space = spaces.Dict({
            'heads': spaces.Box(np.tile(np.array([-1, -1, 0], np.float32), (C, 1)),
                                np.ones((C, 3), np.float32), dtype=np.float32),
            'detected': spaces.Box(0, 1, (C, T), np.float32),
            'confidence': spaces.Box(0, 1, (C, T), np.float32),
            'offsets': spaces.Box(-0.5, 0.5, (C, T, 2), np.float32),
            'area': spaces.Box(0, 1, (C, T), np.float32),
            'bearing': spaces.Box(-1, 1, (C, T), np.float32),
        })
        self.world: World | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        scen = options.get('scenario')
        if isinstance(scen, Scenario):
            if len(scen.cameras) != self.C or len(scen.targets) > self.T:
                raise ValueError(f'scenario {scen.name}: needs {self.C} cameras and <= {self.T} targets')
            scenario = scen
        else:
            idx = int(scen) if scen is not None else int(self.np_random.integers(self.source.n))
            scenario = self.source.get(idx)
        self.world = World(scenario, seed=int(self.np_random.integers(2 ** 31)), params=self.params,
                           rule=self.rule)
        self.steps = 0
        return self._observe()

    def step(self, action):
        if self.world is None:
            raise RuntimeError('step() before reset()')
        w = self.world
        if isinstance(action, (list, tuple)) and any(isinstance(a, HeadCommand) or a is None for a in action):
            if len(action) != self.C:
                raise ValueError(f'action: need {self.C} commands (HeadCommand or None), got {len(action)}')
            for c, cmd in enumerate(action):
                if cmd is not None:
                    w.command(c, cmd)
            dt = self.command_dt
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (self.C, 4) or not np.all(np.isfinite(a)):
                raise ValueError(f'action: must be a finite ({self.C}, 4) array, got shape {a.shape}')
            a = np.clip(a, self.action_space.low, self.action_space.high)
            for c in range(self.C):
                w.command(c, HeadCommand.velocity(pan_rate=float(a[c, 0] * w.cam.max_rate[c, 0]),
                                                  tilt_rate=float(a[c, 1] * w.cam.max_rate[c, 1]),
                                                  zoom_rate=float(a[c, 2]), duration=float(a[c, 3])))
            dt = float(a[:, 3].max())
        w.advance(dt)
        self.steps += 1
        obs, info = self._observe()
        m = info['metrics']
        reward = float(self.reward_fn(w, info) if self.reward_fn else 0.5 * m.coverage + 0.5 * m.mean_confidence)
        terminated = bool(m.num_enhanced == m.num_targets)
        truncated = bool(not terminated and self.steps >= self.max_steps)
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode != 'rgb_array' or self.world is None:
            return None
        from ptz_sim_node.render import render
        tiles = [render(self.world, c, *self.render_size) for c in range(self.C)]
        return np.concatenate(tiles, axis=1)

    def _observe(self):
        w, C, T = self.world, self.C, self.T
        heads = np.zeros((C, 3), np.float32)
        detected = np.zeros((C, T), np.float32)
        conf = np.zeros((C, T), np.float32)
        offsets = np.zeros((C, T, 2), np.float32)
        area = np.zeros((C, T), np.float32)
        bearing = np.zeros((C, T), np.float32)
        dets_all: list[list[Detection]] = []
        # The pose straight from the head arrays: a full HeadState per camera per step would
        # cost more than the rest of this loop.
        pos, lo, hi = w.head.pos, w.cam.lo, w.cam.hi
        heads[:, 0] = pos[:, 0] / math.pi
        heads[:, 1] = pos[:, 1] / (math.pi / 2)
        heads[:, 2] = (pos[:, 2] - lo[:, 2]) / np.maximum(hi[:, 2] - lo[:, 2], 1e-9)
        for c in range(C):
            dets = w.detections_with_rays(c)
            # Slots in image order (left to right): the camera's own ordering, not truth's.
            dets.sort(key=lambda d: (d.cx, d.cy))
            dets_all.append(dets)
            for k, d in enumerate(dets[:T]):
                detected[c, k] = 1.0
                conf[c, k] = d.confidence
                offsets[c, k] = (d.x_offset, d.y_offset)
                area[c, k] = d.area_ratio
                bearing[c, k] = d.bearing / math.pi
        obs = {'heads': np.clip(heads, self.observation_space['heads'].low, 1.0), 'detected': detected,
               'confidence': conf, 'offsets': np.clip(offsets, -0.5, 0.5), 'area': area,
               'bearing': np.clip(bearing, -1.0, 1.0)}
        # Truth: 'metrics' (VERA with the success rule, coverage) for reward and termination only.
        info = {'scenario': w.scenario.name, 'camera_ids': w.camera_ids, 'target_ids': w.target_ids,
                'detections': dets_all, 'metrics': w.metrics(), 'steps': self.steps}
        return obs, info
