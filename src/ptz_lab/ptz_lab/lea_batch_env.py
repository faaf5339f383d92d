"""Many LEA tasks at once on one ``BatchSim``: the LEA's training env at the machine's speed.

``LeaEnv`` steps one camera of one ``World`` at a time and builds Python detections on every
frame; this env runs N single-camera worlds in numpy arrays (``ptz_sim_node.batch.BatchSim``)
and advances them frame by frame together, one frame period per call. What the executor does on
the frames between its decisions (follow the target by position, count the frame for the
success rule, stop the head when the rule holds) is done in arrays over the N worlds; only on a
world's decision frame does Python run for it: its ``StateBuilder``, the reward
(``lea_reward``) and, for the rule controller's demonstrations, its ``HeadState``.

Perception is the executor's without appearance (``LeaEnvConfig.render_features=False``):

- boxes are the simulator's with its box noise, their world direction from the head's pose;
- the target is followed as ``TargetTracker`` + ``FeatureComparator`` do on position alone: the
  nearest detection of its class inside the gate around where its apparent motion (estimated
  from consecutive sightings, smoothed as the tracker does) takes it; the acquisition gate around
  the planner's bearing before the first sighting;
- every velocity command keeps pace with that apparent motion (``VelocityRequest.rates``), and a
  decision frame is the first at the command's end plus ``settle_time`` with the head still;
- a frame without the target is waited out with a STAY of ``miss_wait`` up to ``lost_after``
  frames, then the task ends lost.

Tasks follow each other in each world, as an LEA's do: after a task ends the head either stays
where it is (the next target is taken from a zoomed view, as in planner mode) or first returns to
the camera's start pose (``home_probability``); the next target is one in view below the success
threshold, or (``unseen_probability``) one out of view, which the head first slews to at the
executor's search zoom (``executor.search_view``), aimed at the planner's bearing, distance and
velocity with the errors a planner's track has (``AssignmentNoise``). A world's scenarios are drawn anew every
``horizon`` seconds; tasks still running then are dropped.

Simulator truth serves as in ``LeaEnv`` only: drawing the task and its assignment, the reward (a
rule confirmed on a distractor is a failure) and the metrics. The observation never reads it.

The interface is EnvPool's asynchronous one: ``recv()`` advances until some worlds are at a
decision frame and returns their ids and observations, with every transition completed since
the last call; ``send(ids, actions)`` gives those worlds their actions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ptz_common.success import SuccessRule
from ptz_lea_node.action import TYPE_DIRECTIONS, ActionSpace, ActionType, LeaAction
from ptz_lea_node.comparator import ComparatorConfig
from ptz_lea_node.executor import ExecutorConfig, search_view
from ptz_lea_node.runtime import STAMP_TOLERANCE
from ptz_lea_node.state import (Context, Observation, StateBuilder, input_dim, picture_speeds,
                                zoom_fraction)
from ptz_lea_node.tracker import MAX_PREDICT, MIN_GAP, SMOOTHING
from ptz_sim_node.batch import BatchSim
from ptz_sim_node.confidence import DEFAULT_PARAMS
from ptz_sim_node.geometry import tan_half_hfov

from .lea_cases import error_pool
from .lea_env import LeaEnvConfig
from .lea_reward import lea_reward

# Phases of a world's task.
START, HOMING, SLEWING, ACTING, DECIDING, IDLE = range(6)


@dataclass(frozen=True)
class AssignmentNoise:
    """Errors of the planner's assignment against truth, as ``lea_cases`` draws them: in view,
    Gaussian bearing and elevation and the true distance; out of view, a row of the fused
    tracker's measured errors (``lea_cases.error_pool`` of the scenario's suite)."""
    bearing: float = math.radians(1.0)      # rad, std (in view)
    elevation: float = math.radians(0.3)    # rad, std (in view)


@dataclass(frozen=True)
class BatchLeaConfig:
    env: LeaEnvConfig = field(default_factory=lambda: LeaEnvConfig(render_features=False))
    executor: ExecutorConfig = field(default_factory=ExecutorConfig)
    assignment_noise: AssignmentNoise = field(default_factory=AssignmentNoise)
    inputs: str = 'v2'                 # the state vector (``state.INPUTS``)
    num_envs: int = 64                 # worlds stepped together
    horizon: float = 40.0              # s of simulated time before the worlds are drawn anew
    home_probability: float = 0.5      # a task starts after a return to the start pose
    unseen_probability: float = 0.3    # the task's target starts out of view
    max_distance: float = 250.0        # m, farthest out-of-view target assigned
    min_confidence: float = 0.25       # in-view targets: noise-free confidence in [this, threshold)

    def validate(self) -> None:
        if self.num_envs < 1:
            raise ValueError(f'num_envs must be >= 1, got {self.num_envs}')
        if self.horizon <= 0:
            raise ValueError(f'horizon must be > 0 s, got {self.horizon}')
        for name in ('home_probability', 'unseen_probability'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {getattr(self, name)}')
        input_dim(self.inputs)


@dataclass
class Transitions:
    """Transitions completed since the last ``recv``, as arrays."""
    obs: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    terminal: np.ndarray          # episode ended (done or lost): no bootstrap
    ids: np.ndarray               # which world
    ended: np.ndarray             # the transition ended its episode (terminal or truncated)
    success: np.ndarray           # the episode ended with the target enhanced (truth: metrics)
    params: np.ndarray | None = None   # what ``send`` was given with the action (or None)


class BatchLeaEnv:
    def __init__(self, scenarios, space: ActionSpace, cfg: BatchLeaConfig = BatchLeaConfig(),
                 seed: int = 0):
        cfg.validate()
        frame_rates = {c.frame_rate for s in scenarios for c in s.cameras}
        if len(frame_rates) != 1 or any(len(s.cameras) != 1 for s in scenarios):
            raise ValueError('BatchLeaEnv needs single-camera scenarios with one frame rate')
        self.pool = list(scenarios)
        self.cfg, self.space = cfg, space
        self.ecfg = cfg.env
        self.comparator: ComparatorConfig = cfg.executor.comparator
        self.rule = SuccessRule(self.ecfg.success_threshold, self.ecfg.confirm_frames)
        self.period = 1.0 / frame_rates.pop()
        self.dim = input_dim(cfg.inputs)
        self.rng = np.random.default_rng(seed)
        self.d_max = space.durations[-1]
        self.directions = np.asarray(TYPE_DIRECTIONS[:space.num_types], dtype=np.float64)
        self.builders = [StateBuilder() for _ in range(cfg.num_envs)]
        self.decisions = 0
        self._done: list[tuple] = []
        self.params: np.ndarray | None = None
        self._new_worlds()

    # ---- worlds -------------------------------------------------------------------------
    def _new_worlds(self) -> None:
        n = self.cfg.num_envs
        picks = self.rng.integers(len(self.pool), size=n)
        self.scen = [self.pool[i] for i in picks]
        self.sim = BatchSim(self.scen, seed=int(self.rng.integers(2 ** 31)), rule=self.rule)
        cam = self.sim.cam
        self.mount_yaw = cam.mount_yaw[:, 0]
        self.max_rate = cam.max_rate[:, 0, :]
        self.aspect = cam.sensor_h[:, 0] / cam.sensor_w[:, 0]
        T = self.sim.T
        self.vehicle = np.zeros((n, T), dtype=bool)
        for i, s in enumerate(self.scen):
            self.vehicle[i, :len(s.targets)] = [t.class_name == 'vehicle' for t in s.targets]
        self.phase = np.full(n, START)
        self.focus = np.zeros(n, dtype=np.int64)
        self.kind_vehicle = np.zeros(n, dtype=bool)
        self.assigned = np.zeros((n, 3))          # bearing, elevation, distance
        self.assigned_t = np.zeros(n)
        self.tracking = np.zeros(n, dtype=bool)
        self.last = np.zeros((n, 5))              # stamp, bearing, elevation, rate_b, rate_e
        self.gap = np.zeros(n)
        self.streak = np.zeros(n, dtype=np.int64)
        self.ready = np.zeros(n)
        self.limit = np.zeros(n)
        self.misses = np.zeros(n, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.elapsed = np.zeros(n)
        self.cmd_start = np.zeros(n)
        self.action = np.zeros(n, dtype=np.int64)
        self.prev_vec = np.zeros((n, self.dim), dtype=np.float32)
        self.prev_obs: list[Observation | None] = [None] * n
        self.last_states: list = [None] * n       # the LeaState behind prev_vec
        self.assigned_vel = np.zeros((n, 2))     # m/s, the assignment's ground velocity
        self.at_home = np.ones(n, dtype=bool)
        self.world_end = float(self.sim.time.max()) + self.cfg.horizon
        self.frame = self._perceive()

    # ---- perception in arrays -----------------------------------------------------------
    def _perceive(self) -> dict:
        o = self.sim.observe()
        v = self.sim.view()
        p = DEFAULT_PARAMS
        noise = self.rng.standard_normal((4,) + o['detected'][:, 0].shape)
        w = (v.u1 - v.u0)[:, 0] / self.sim.cam.sensor_w[:, :1]
        h = (v.v1 - v.v0)[:, 0] / self.sim.cam.sensor_h[:, :1]
        x = o['x_offset'][:, 0] + p.box_noise * w * noise[0]
        y = o['y_offset'][:, 0] + p.box_noise * h * noise[1]
        area = o['area_ratio'][:, 0] * np.exp(p.box_noise * (noise[2] + noise[3]))
        pan, tilt, lz = (self.sim.head.pos[:, 0, k] for k in range(3))
        th = tan_half_hfov(self.sim.cam, self.sim.head.pos[..., 2])[:, 0]
        hfov = 2 * np.arctan(th)
        vfov = 2 * np.arctan(th * self.aspect)
        yaw = self.mount_yaw + pan
        # The box centre's world direction (pinhole; x grows right, bearing grows left).
        bearing = yaw[:, None] - np.arctan(2 * x * th[:, None])
        elevation = tilt[:, None] - np.arctan(2 * y * (th * self.aspect)[:, None])
        moving = np.any(self.sim.head.current[:, 0] != 0, axis=-1)
        return dict(detected=o['detected'][:, 0], confidence=o['confidence'][:, 0], x=x, y=y,
                    area=area, truncated=o['truncated'][:, 0], bearing=bearing, elevation=elevation,
                    expected=o['expected'][:, 0], pan=pan, tilt=tilt, zoom=np.exp(lz), hfov=hfov,
                    vfov=vfov, moving=moving, time=self.sim.time.copy())

    def _match(self, f: dict, rows: np.ndarray) -> np.ndarray:
        """The slot the position comparator takes for the task's target in worlds ``rows`` on
        frame ``f`` (-1: none): the nearest detection of the target's class inside the gate
        around its predicted direction."""
        c = self.comparator
        now = f['time'][rows]
        track = self.tracking[rows]
        age = np.where(track, now - self.last[rows, 0], now - self.assigned_t[rows])
        dt = np.minimum(np.maximum(age, 0.0), MAX_PREDICT)
        pb = np.where(track, self.last[rows, 1] + self.last[rows, 3] * dt, self.assigned[rows, 0])
        pe = np.where(track, self.last[rows, 2] + self.last[rows, 4] * dt, self.assigned[rows, 1])
        agec = np.minimum(np.maximum(age, 0.0), c.max_age)
        gate = np.where(track, c.track_gate + c.track_gate_fov * f['hfov'][rows] + c.gate_growth * agec,
                        c.position_gate + c.gate_growth * agec)
        db = np.angle(np.exp(1j * (f['bearing'][rows] - pb[:, None])))
        de = f['elevation'][rows] - pe[:, None]
        ang = np.hypot(db * np.cos(pe)[:, None], de)
        ok = f['detected'][rows] & (self.vehicle[rows] == self.kind_vehicle[rows, None])
        ok &= ang <= gate[:, None]
        ang = np.where(ok, ang, np.inf)
        best = np.argmin(ang, axis=1)
        return np.where(np.isfinite(ang[np.arange(len(rows)), best]), best, -1)

    def _sighting(self, f: dict, rows: np.ndarray, slot: np.ndarray) -> None:
        """Fold a find into the apparent-motion estimate (``TargetTracker._observe``)."""
        seen = slot >= 0
        r, s = rows[seen], slot[seen]
        now = f['time'][r]
        b, e = f['bearing'][r, s], f['elevation'][r, s]
        had = self.tracking[r]
        gap = now - self.last[r, 0]
        smooth = had & (gap >= MIN_GAP)
        a = SMOOTHING
        gsafe = np.where(smooth, gap, 1.0)
        rb = np.where(smooth, a * np.angle(np.exp(1j * (b - self.last[r, 1]))) / gsafe
                      + (1 - a) * self.last[r, 3], np.where(had, self.last[r, 3], 0.0))
        re = np.where(smooth, a * (e - self.last[r, 2]) / gsafe + (1 - a) * self.last[r, 4],
                      np.where(had, self.last[r, 4], 0.0))
        self.gap[r] = np.where(had, np.maximum(gap, 0.0), 0.0)
        self.last[r] = np.stack([now, b, e, rb, re], axis=1)
        self.tracking[r] = True

    # ---- the loop -----------------------------------------------------------------------
    def recv(self) -> tuple[np.ndarray, np.ndarray, Transitions]:
        """(ids, observations) of the worlds waiting for an action, and the transitions
        completed since the last call."""
        while True:
            self._start_tasks()
            waiting = np.flatnonzero(self.phase == DECIDING)
            if waiting.size:
                return waiting, self.prev_vec[waiting].copy(), self._flush()
            self._advance()

    def send(self, ids: np.ndarray, actions: np.ndarray, durations=None, params=None) -> None:
        """Actions for waiting worlds ``ids``: indices of the space's (type x duration grid), or
        with ``durations`` (s, clipped to the grid's range; P-DQN's continuous parameter) types.
        ``params`` (len(ids), P): whatever the learner wants back with the transition (P-DQN:
        every type's duration parameter), returned in ``Transitions.params``."""
        ids = np.asarray(ids, dtype=np.int64)
        actions = np.asarray(actions, dtype=np.int64)
        if np.any(self.phase[ids] != DECIDING):
            raise ValueError('send: some of these worlds are not waiting for an action')
        grid = np.asarray(self.space.durations)
        if durations is None:
            kinds, di = np.divmod(actions, len(grid))
            seconds = grid[di]
        else:
            kinds = actions
            seconds = np.clip(np.asarray(durations, dtype=np.float64), grid[0], grid[-1])
        if np.any((kinds < 0) | (kinds >= self.space.num_types)):
            raise ValueError(f'send: action types must be in 0..{self.space.num_types - 1}')
        for i, k, d in zip(ids.tolist(), kinds.tolist(), seconds.tolist()):
            self.builders[i].record(LeaAction(k if k >= len(ActionType) else ActionType(k), d))
        self.action[ids] = actions
        if params is not None:
            params = np.asarray(params, dtype=np.float32)
            if self.params is None or self.params.shape[1] != params.shape[1]:
                self.params = np.zeros((self.cfg.num_envs, params.shape[1]), np.float32)
            self.params[ids] = params
        self.elapsed[ids] = 0.0
        self._command(ids, kinds, seconds)
        self.steps[ids] += 1
        self.decisions += len(ids)

    def _command(self, ids: np.ndarray, kinds: np.ndarray, dur: np.ndarray) -> None:
        """Velocity commands of types ``kinds`` for ``dur`` s on worlds ``ids``, keeping pace
        with the followed target's apparent motion."""
        dirs = self.directions[kinds]
        f = self.frame
        speed = self.space.cfg.proportional_speed(f['hfov'][ids])
        follow = np.where(self.tracking[ids, None], self.last[ids, 3:5], 0.0)
        mr = self.max_rate[ids]
        pan = np.clip(dirs[:, 0] * speed * mr[:, 0] + follow[:, 0], -mr[:, 0], mr[:, 0]) / mr[:, 0]
        tilt = np.clip(dirs[:, 1] * speed * mr[:, 1] + follow[:, 1], -mr[:, 1], mr[:, 1]) / mr[:, 1]
        zoom = dirs[:, 2] * self.space.cfg.zoom_rate_fraction
        n = self.cfg.num_envs
        rates = np.zeros((n, 1, 3))
        rates[ids, 0] = np.stack([pan, tilt, zoom], axis=1)
        durations = np.ones((n, 1))
        durations[ids, 0] = dur
        where = np.zeros((n, 1), dtype=bool)
        where[ids, 0] = True
        self.sim.command_velocity(rates, durations, where)
        now = self.sim.time[ids]
        self.cmd_start[ids] = now
        self.ready[ids] = now + dur + self.ecfg.settle_time - STAMP_TOLERANCE
        self.limit[ids] = self.ready[ids] + self.ecfg.still_timeout
        self.phase[ids] = ACTING

    def _advance(self) -> None:
        """One frame period for every world, then what each world's phase does with it."""
        if float(self.sim.time.min()) >= self.world_end:
            self._new_worlds()
            return
        self.sim.advance(self.period)
        f = self.frame = self._perceive()
        acting = np.flatnonzero(self.phase == ACTING)
        if acting.size:
            self._acting(f, acting)
        moving = np.flatnonzero((self.phase == HOMING) | (self.phase == SLEWING))
        if moving.size:
            self._arrivals(f, moving)
        idle = (self.phase == IDLE) & (f['time'] >= self.limit)
        self.phase[idle] = START

    def _acting(self, f: dict, rows: np.ndarray) -> None:
        now = f['time'][rows]
        ready = (now >= self.ready[rows]) & (~f['moving'][rows] | (now >= self.limit[rows]))
        slot = self._match(f, rows)
        # Decision frames find (and follow) the target; the others only peek at it.
        self._sighting(f, rows[ready], slot[ready])
        conf = np.where(slot >= 0, f['confidence'][rows, np.maximum(slot, 0)], 0.0)
        self.streak[rows] = self.rule.update(self.streak[rows], conf)
        confirmed = (slot >= 0) & self.rule.confirmed(self.streak[rows])
        if np.any(confirmed & ~ready):
            stop = np.zeros((self.cfg.num_envs, 1), dtype=bool)
            stop[rows[confirmed & ~ready], 0] = True
            self.sim.stop(stop)
        decide = ready | confirmed
        miss = decide & (slot < 0) & (self.misses[rows] < self.ecfg.lost_after - 1)
        if np.any(miss):
            m = rows[miss]
            self.misses[m] += 1
            self.elapsed[m] += now[miss] - self.cmd_start[m]
            self._command(m, np.zeros(len(m), dtype=np.int64), np.full(len(m), self.ecfg.miss_wait))
        for k in np.flatnonzero(decide & ~miss).tolist():
            self._decision(int(rows[k]), int(slot[k]), bool(confirmed[k]), f)

    def _observation(self, i: int, slot: int, f: dict) -> Observation:
        zf = zoom_fraction(float(f['zoom'][i]), self.scen[i].cameras[0].zoom_limits)
        if slot < 0:
            return Observation(visible=False, zoom_fraction=zf)
        return Observation(visible=True, x_offset=float(f['x'][i, slot]), y_offset=float(f['y'][i, slot]),
                           area=float(f['area'][i, slot]), confidence=float(f['confidence'][i, slot]),
                           truncated=bool(f['truncated'][i, slot]), zoom_fraction=zf)

    def _vector(self, i: int, obs: Observation, slot: int, f: dict) -> np.ndarray:
        cam = self.scen[i].cameras[0]
        hfov, vfov = float(f['hfov'][i]), float(f['vfov'][i])
        pan_speed, tilt_speed = picture_speeds(hfov, vfov, cam.max_pan_rate, cam.max_tilt_rate,
                                               self.space.cfg)
        ctx = Context(hfov=hfov, pan_speed=pan_speed, tilt_speed=tilt_speed,
                      vehicle=bool(slot >= 0 and self.vehicle[i, slot]),
                      distance=float(self.assigned[i, 2]), unseen_for=float(self.gap[i]),
                      x_rate=-float(self.last[i, 3]) / hfov if self.tracking[i] else 0.0,
                      y_rate=-float(self.last[i, 4]) / vfov if self.tracking[i] else 0.0)
        self.last_states[i] = self.builders[i].build(obs, ctx)
        return self.last_states[i].network_input(self.d_max, self.cfg.inputs)

    def _decision(self, i: int, slot: int, confirmed: bool, f: dict) -> None:
        obs = self._observation(i, slot, f)
        self.misses[i] = 0
        elapsed = self.elapsed[i] + f['time'][i] - self.cmd_start[i]
        wrong = confirmed and slot != self.focus[i]
        reward, terminal = lea_reward(self.prev_obs[i], obs, elapsed, self.ecfg.reward,
                                      done=confirmed, wrong_target=wrong)
        vec = self._vector(i, obs, slot, f)
        truncated = not terminal and self.steps[i] >= self.ecfg.max_steps
        self._done.append((self.prev_vec[i].copy(), self.action[i], reward, vec, terminal, i,
                           terminal or truncated, confirmed and not wrong,
                           None if self.params is None else self.params[i].copy()))
        self.prev_obs[i], self.prev_vec[i] = obs, vec
        self.phase[i] = START if (terminal or truncated) else DECIDING

    def _flush(self) -> Transitions:
        d, self._done = self._done, []
        if not d:
            z = np.zeros(0)
            return Transitions(np.zeros((0, self.dim), np.float32), z.astype(np.int64), z,
                               np.zeros((0, self.dim), np.float32), z.astype(bool),
                               z.astype(np.int64), z.astype(bool), z.astype(bool))
        cols = list(zip(*d))
        params = None if any(p is None for p in cols[8]) else np.stack(cols[8])
        return Transitions(np.stack(cols[0]), np.asarray(cols[1], np.int64),
                           np.asarray(cols[2], np.float64), np.stack(cols[3]),
                           np.asarray(cols[4], bool), np.asarray(cols[5], np.int64),
                           np.asarray(cols[6], bool), np.asarray(cols[7], bool), params)

    # ---- task starts --------------------------------------------------------------------
    def _start_tasks(self) -> None:
        for i in np.flatnonzero(self.phase == START).tolist():
            if not self.at_home[i] and self.rng.random() < self.cfg.home_probability:
                self._go(i, *self._home(i), HOMING)
            else:
                self._choose(i)

    def _home(self, i: int) -> tuple[float, float, float]:
        c = self.scen[i].cameras[0]
        return c.pan, c.tilt, c.zoom

    def _go(self, i: int, pan: float, tilt: float, zoom: float, phase: int) -> None:
        n = self.cfg.num_envs
        where = np.zeros((n, 1), dtype=bool)
        where[i, 0] = True
        full = np.zeros((n, 1))
        self.sim.command_absolute(full + pan, full + tilt, full + zoom, where)
        self.cmd_start[i] = self.sim.time[i]
        self.limit[i] = self.sim.time[i] + 3 * self.ecfg.still_timeout + 10.0
        self.phase[i] = phase

    def _arrivals(self, f: dict, rows: np.ndarray) -> None:
        now = f['time'][rows]
        arrived = ~f['moving'][rows] | (now >= self.limit[rows])
        for i in rows[arrived].tolist():
            if self.phase[i] == HOMING:
                self.at_home[i] = True
                self._choose(i)
            else:
                self._acquire(i, f)

    def _choose(self, i: int) -> None:
        """Draw the next task of world ``i`` on its latest frame (truth draws the task)."""
        f = self.frame
        n_t = len(self.scen[i].targets)
        exp = f['expected'][i, :n_t]
        in_view = np.flatnonzero((exp >= self.cfg.min_confidence) & (exp < self.ecfg.success_threshold))
        unseen = []
        if in_view.size == 0 or self.rng.random() < self.cfg.unseen_probability:
            unseen = self._unseen_candidates(i)
        if len(unseen):
            t = int(self.rng.choice(unseen))
            self._assign(i, t, unseen=True)
            zoom, _, _ = search_view(self.sim.head_state(i), float(self.assigned[i, 2]), self.cfg.executor)
            b = self._lead(i)
            cam = self.scen[i].cameras[0]
            pan = math.remainder(b - cam.mount_yaw, 2 * math.pi)
            pan = min(max(pan, cam.pan_limits[0]), cam.pan_limits[1])
            tilt = min(max(float(self.assigned[i, 1]), cam.tilt_limits[0]), cam.tilt_limits[1])
            self.at_home[i] = False
            self._go(i, pan, tilt, zoom, SLEWING)
            return
        if in_view.size:
            self._assign(i, int(self.rng.choice(in_view)), unseen=False)
            self._acquire(i, f)
            return
        if not self.at_home[i]:
            self._go(i, *self._home(i), HOMING)
        else:
            # Nothing to do here now: look again in a second (targets walk into view).
            self.phase[i] = IDLE
            self.limit[i] = float(self.sim.time[i]) + 1.0

    def _unseen_candidates(self, i: int) -> list[int]:
        f, sim = self.frame, self.sim
        cam = self.scen[i].cameras[0]
        out = []
        for t in range(len(self.scen[i].targets)):
            if f['expected'][i, t] > 0:
                continue
            dx, dy = sim.xy[i, t] - np.asarray(cam.position)
            pan = math.remainder(math.atan2(dy, dx) - cam.mount_yaw, 2 * math.pi)
            if math.hypot(dx, dy) <= self.cfg.max_distance and cam.pan_limits[0] <= pan <= cam.pan_limits[1]:
                out.append(t)
        return out

    def _assign(self, i: int, t: int, unseen: bool) -> None:
        """The planner's assignment of target ``t`` to world ``i``: truth with its errors."""
        nz, sim = self.cfg.assignment_noise, self.sim
        cam = self.scen[i].cameras[0]
        tgt = self.scen[i].targets[t]
        dx, dy = sim.xy[i, t] - np.asarray(cam.position)
        dist = math.hypot(dx, dy)
        e = math.atan2(0.5 * tgt.size[2] - cam.height, dist)
        self.focus[i] = t
        self.kind_vehicle[i] = bool(self.vehicle[i, t])
        if unseen:
            pool = error_pool(self.scen[i].name.split('-')[0])
            eb, ee, ed, evx, evy, _ = pool[int(self.rng.integers(len(pool)))]
            self.assigned[i] = (math.atan2(dy, dx) + eb, e + ee, dist * math.exp(ed))
            self.assigned_vel[i] = sim.vel[i, t] + (evx, evy)
        else:
            g = self.rng.standard_normal(2)
            self.assigned[i] = (math.atan2(dy, dx) + nz.bearing * g[0], e + nz.elevation * g[1], dist)
            self.assigned_vel[i] = 0.0
        self.assigned_t[i] = float(sim.time[i])
        self.tracking[i] = False
        self.gap[i] = 0.0
        self.streak[i] = 0
        self.steps[i] = 0
        self.misses[i] = 0
        self.builders[i].reset()

    def _lead(self, i: int) -> float:
        """The bearing to aim at: where the assignment's velocity takes the target by the time
        a slew there ends (``TargetTracker.lead``'s fixed point, on pan alone)."""
        cam = self.scen[i].cameras[0]
        b0, _, d = self.assigned[i]
        x0, y0 = cam.position[0] + d * math.cos(b0), cam.position[1] + d * math.sin(b0)
        vx, vy = self.assigned_vel[i]
        t, b = 0.0, b0
        pan0 = float(self.sim.head.pos[i, 0, 0])
        for _ in range(8):
            pan = math.remainder(b - cam.mount_yaw, 2 * math.pi)
            t = min(abs(math.remainder(pan - pan0, 2 * math.pi)) / cam.max_pan_rate, 12.0)
            b = math.atan2(y0 + vy * t - cam.position[1], x0 + vx * t - cam.position[0])
        return b

    def _acquire(self, i: int, f: dict) -> None:
        """The task's first frame: the comparator looks for the target; found, the first
        decision waits, else the task is dropped (no transition) and another is drawn."""
        rows = np.array([i])
        if self.phase[i] == SLEWING:
            # The assignment's position has moved on with its velocity since the decision.
            cam = self.scen[i].cameras[0]
            age = min(float(f['time'][i] - self.assigned_t[i]), 12.0)
            b0, e0, d = self.assigned[i]
            x = cam.position[0] + d * math.cos(b0) + self.assigned_vel[i, 0] * age
            y = cam.position[1] + d * math.sin(b0) + self.assigned_vel[i, 1] * age
            self.assigned[i, 0] = math.atan2(y - cam.position[1], x - cam.position[0])
            self.assigned_t[i] = float(f['time'][i])
        slot = int(self._match(f, rows)[0])
        if slot < 0:
            self.phase[i] = START
            return
        self._sighting(f, rows, np.array([slot]))
        self.streak[i] = int(self.rule.update(0, float(f['confidence'][i, slot])))
        obs = self._observation(i, slot, f)
        self.prev_obs[i] = obs
        self.prev_vec[i] = self._vector(i, obs, slot, f)
        self.phase[i] = DECIDING

    # ---- for the rule controller ----------------------------------------------------------
    def states(self, ids) -> list:
        """(LeaState, HeadState) of waiting worlds, for a policy that reads the head."""
        return [(self.last_states[i], self.sim.head_state(i)) for i in np.asarray(ids).tolist()]
