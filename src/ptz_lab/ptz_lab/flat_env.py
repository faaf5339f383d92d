"""The flat, camera-level multi-agent env of the MADDPG baseline (paper section 4.4, table 2).

No planner and no LEA executor: at every *joint step* each camera itself picks

- an LEA **action type** (``ptz_lea_node.action.ActionType``: stay, up, down, left, right,
  zoom in, zoom out);
- a continuous **duration** in seconds, within the LEA's duration range ``[d_min, d_max]``
  (the shortest and longest entries of its duration grid, as P-DQN's continuous duration).

The head moves with the LEA's own motion primitive: ``ActionSpace.velocity(action, hfov)``
(pan/tilt at a speed proportional to the field of view, zoom at the zoom speed) turned into
rates by ``VelocityRequest.rates(head)`` and sent as one ``HeadCommand.velocity`` to
``World.command``, as ``LocalExecutor`` does while enhancing. The LEA adds the tracked
target's apparent motion to those rates (its tracker's ``follow``); a flat agent has no
tracker, so it sends none. The World clamps rates and positions to each head's limits.

**A joint step.** Every camera's move starts at the same instant; then the World advances in
frames of the scenario's frame period (``scenario.dt``, one ``advance`` = one frame, so the
success rule's consecutive frames are real frames) until the longest chosen duration plus a
settle time (0.2 s, the LEA runtime's ``settle_time``) has passed. The step's observation is
its last frame. Moves shorter than the longest simply end and the head stands still.

**Observation** (never simulator truth), per camera, a vector of ``obs_dim`` numbers:

- head: pan and tilt mapped from their limits to [-1, 1], zoom as the LEA's log zoom fraction
  (``ptz_lea_node.state.zoom_fraction``) mapped to [-1, 1] (``World.head_state``, PtzState);
- K = 4 detection slots, the camera's detections (``World.detections_with_rays``, what
  sim_node publishes) sorted by confidence, highest first, each
  ``[x_offset, y_offset, width / W, height / H, confidence, one-hot class (CLASSES), present]``,
  empty slots all zero. ``Detection.truth_id`` is never read for the observation.

**Reward** (eq. 8-10, lambda = 0.5, plus the success term; simulator truth, allowed for
rewards and metrics only), on the step's last frame:
``r = lambda * coverage + (1 - lambda) * mean_i C_i + enhance_weight * newly / targets``, with

- coverage the share of the scenario's targets some camera detects
  (``(World.observed_confidence() > 0).any(axis=0).mean()``);
- C_i the score of what camera i looks at: its detection nearest the image centre in that frame
  (0 without one). The mean runs over all cameras, as in ``option_env``;
- newly the targets the success rule confirmed during the step (``World.enhanced``).

Version 1 of this env (the README's 0 % rows) let each camera pick a detection "slot" whose score
was paid, an action that moved nothing: the best-scoring box of a wide view paid more than the
risk of zooming, so MADDPG learned to stay wide. Now the score paid is the one the camera's
pointing and zoom produce, and confirming a target pays as it does the planner's
``enhance_bonus`` (``option_env``).

**Episode end**: terminated when the simulator's success rule holds for every target
(``World.enhanced().all()``); truncated when ``max_episode_time`` (60 s in training; ``evaluate`` gives
every method the same budget, 30 s by default) of simulated time has passed since reset: a step is cut
at that moment. ``record()`` hands the episode to the metrics (``record.EpisodeRecorder``,
one metrics step per joint step).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ptz_common.command import HeadCommand
from ptz_lea_node.action import NUM_TYPES, ActionConfig, ActionSpace, ActionType, LeaAction
from ptz_lea_node.state import zoom_fraction
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES
from ptz_sim_node.world import World

from .metrics import EpisodeRecord, enhanced_share
from .record import EpisodeRecorder
from .scenario_pool import ScenarioPool

CLASSES = ('person', 'vehicle')
HEAD_FEATURES = ('pan', 'tilt', 'zoom')
SLOT_FEATURES = ('x_offset', 'y_offset', 'width', 'height', 'confidence',
                 *(f'class_{c}' for c in CLASSES), 'present')
TIME_TOLERANCE = 1e-6    # s: float sums of frame periods must not add or drop a frame


@dataclass(frozen=True)
class FlatEnvConfig:
    suite: str = 'base'              # scenarios drawn uniformly from this suite
    suite_seed: int = 100            # training keeps to 100..999; evaluation uses 0, validation 50
    scenarios: tuple = ()            # Scenario objects to draw from instead of the suite
    max_detections: int = 4          # K, detection slots per camera
    action: ActionConfig = field(default_factory=ActionConfig)   # the LEA's motion primitive
    settle_time: float = 0.2         # s after the longest move before the step's frame
    max_episode_time: float = 60.0   # s of simulated time before truncation
    coverage_weight: float = 0.5     # lambda of eq. 10
    enhance_weight: float = 1.0      # reward per newly confirmed target, as a share of the targets

    def validate(self) -> None:
        problems = []
        if not self.scenarios and self.suite not in SIZES:
            problems.append(f'suite {self.suite!r} is not one of {list(SIZES)}')
        if not all(isinstance(s, Scenario) for s in self.scenarios):
            problems.append('scenarios must be ptz_sim_node Scenario objects')
        if self.max_detections < 1:
            problems.append(f'max_detections must be >= 1, got {self.max_detections}')
        if not self.settle_time >= 0:
            problems.append(f'settle_time must be >= 0, got {self.settle_time}')
        if not self.max_episode_time > 0:
            problems.append(f'max_episode_time must be > 0, got {self.max_episode_time}')
        if not 0.0 <= self.coverage_weight <= 1.0:
            problems.append(f'coverage_weight must be in [0, 1], got {self.coverage_weight}')
        if not (self.enhance_weight >= 0.0 and math.isfinite(self.enhance_weight)):
            problems.append(f'enhance_weight must be a finite number >= 0, got {self.enhance_weight}')
        if problems:
            raise ValueError('flat env: ' + '; '.join(problems))
        self.action.validate()

    @property
    def obs_dim(self) -> int:
        return len(HEAD_FEATURES) + self.max_detections * len(SLOT_FEATURES)


def head_features(head) -> list[float]:
    """Pan, tilt and log zoom of a PtzState, each mapped from its limits to [-1, 1]."""
    def span(x, lo, hi):
        return 2.0 * (min(max(x, lo), hi) - lo) / (hi - lo) - 1.0
    return [span(head.pan, head.pan_min, head.pan_max), span(head.tilt, head.tilt_min, head.tilt_max),
            2.0 * zoom_fraction(head.zoom, head.zoom_limits) - 1.0]


def slot_features(det) -> list[float]:
    """One detection slot: box centre offset, box size (image fractions), score, class, present."""
    cls = [1.0 if det.class_name == c else 0.0 for c in CLASSES]
    return [det.x_offset, det.y_offset, det.width / det.image_width, det.height / det.image_height,
            det.confidence, *cls, 1.0]


class FlatEnv:
    """Gymnasium-style: ``reset(seed, options) -> (obs, info)`` with obs of shape
    (cameras, ``obs_dim``), and ``step(actions) -> (obs, reward, terminated, truncated, info)``
    with ``actions`` of shape (cameras, 2): action type, duration (module docstring).
    ``options``: ``scenario`` (a Scenario, or an index into the suite / ``scenarios``) and
    ``world_seed`` (the World's noise stream), both drawn from the env's rng by default."""

    def __init__(self, cfg: FlatEnvConfig = FlatEnvConfig()):
        cfg.validate()
        self.cfg = cfg
        self.space = ActionSpace(cfg.action)
        self.d_min, self.d_max = self.space.durations[0], self.space.durations[-1]
        self.obs_dim = cfg.obs_dim
        self.rng = np.random.default_rng()
        self._pool = ScenarioPool(cfg.suite, cfg.suite_seed, cfg.scenarios)
        self.world: World | None = None
        self.total_steps = 0             # joint steps since construction (speed reports)

    @property
    def num_cameras(self) -> int:
        if self.world is None:
            raise RuntimeError('flat env: reset() first')
        return self.world.num_cameras

    # ---- episode -------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        scenario, world_seed = self._pool.episode(options, self.rng)
        self.world = World(scenario, seed=int(world_seed))
        self.recorder = EpisodeRecorder(self.world)   # truth: reward, termination, metrics
        self.steps = 0
        self.over = False
        obs = self._observe()
        info = {'scenario': scenario.name, 'world_seed': int(world_seed),
                'target_ids': self.world.target_ids, 'sim_time': 0.0,
                'detection_truth': self._detection_truth()}
        return obs, info

    def record(self) -> EpisodeRecord:
        """The episode so far as the metrics read it (one entry per joint step)."""
        return self.recorder.record()

    # ---- one joint step --------------------------------------------------------------------
    def check_actions(self, actions) -> list[tuple[ActionType, float]]:
        """(type, duration) per camera from a (cameras, 2) array; ValueError otherwise."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f'flat env: actions must be numbers of shape ({self.num_cameras}, 2) '
                             f'(action type, duration): {exc}') from None
        if a.shape != (self.num_cameras, 2):
            raise ValueError(f'flat env: actions must have shape ({self.num_cameras}, 2) '
                             f'(action type, duration per camera), got {a.shape}')
        if not np.all(np.isfinite(a)):
            raise ValueError(f'flat env: actions must be finite, got {a.tolist()}')
        out = []
        for c, (kind, duration) in enumerate(a.tolist()):
            if kind != int(kind) or not 0 <= kind < NUM_TYPES:
                raise ValueError(f'flat env: camera {c} action type {kind} is not an integer in '
                                 f'0..{NUM_TYPES - 1}')
            # A float through exp/log may land a hair outside the range: tolerate, then clamp.
            if not self.d_min - 1e-9 <= duration <= self.d_max + 1e-9:
                raise ValueError(f'flat env: camera {c} duration {duration} s is outside '
                                 f'[{self.d_min}, {self.d_max}]')
            out.append((ActionType(int(kind)), min(max(duration, self.d_min), self.d_max)))
        return out

    def step(self, actions):
        if self.world is None:
            raise RuntimeError('flat env: reset() before step()')
        if self.over:
            raise RuntimeError('flat env: the episode is over; reset() first')
        chosen = self.check_actions(actions)
        w, cfg = self.world, self.cfg
        t0 = w.time
        enhanced_before = w.enhanced()
        for c, (kind, duration) in enumerate(chosen):
            head = w.head_state(c)
            v = self.space.velocity(LeaAction(kind, duration), head.hfov)
            pan, tilt, zoom = v.rates(head)
            w.command(c, HeadCommand.velocity(pan, tilt, zoom, v.duration))
        longest = max(d for _, d in chosen)
        frames = max(1, math.ceil((longest + cfg.settle_time) / w.scenario.dt - TIME_TOLERANCE))
        stop = self.recorder.start_time + cfg.max_episode_time
        for _ in range(frames):
            if w.time >= stop - TIME_TOLERANCE:
                break
            w.advance(min(w.scenario.dt, stop - w.time))
            self.recorder.frame()
        self.recorder.step_end()
        self.steps += 1
        self.total_steps += 1
        obs = self._observe()

        # Truth from here on: reward, termination and metrics, never the observation.
        observed = w.observed_confidence()
        cov = float((observed > 0).any(axis=0).mean()) if w.num_targets else 1.0
        looked = [self._centred(c) for c in range(w.num_cameras)]
        confs = np.array([0.0 if d is None else float(d.confidence) for d in looked])
        enhanced = w.enhanced()
        newly = int(np.count_nonzero(enhanced & ~enhanced_before))
        lam = cfg.coverage_weight
        reward = lam * cov + (1.0 - lam) * float(confs.mean())
        if w.num_targets:
            reward += cfg.enhance_weight * newly / w.num_targets
        terminated = bool(enhanced.all())
        truncated = not terminated and w.time >= stop - TIME_TOLERANCE
        self.over = terminated or truncated
        info = {'step': self.steps, 'sim_time': w.time, 'step_time': w.time - t0,
                'coverage': cov, 'confidence': float(confs.mean()),
                'camera_confidence': dict(zip(w.camera_ids, confs.tolist())),
                'looked_at': tuple(None if d is None else int(d.truth_id) for d in looked),
                'newly_enhanced': newly,
                'target_ids': w.target_ids, 'enhanced': tuple(bool(x) for x in enhanced),
                'vera': enhanced_share(enhanced),
                'detection_truth': self._detection_truth()}
        return obs, reward, terminated, truncated, info

    # ---- what the cameras see -------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        """(cameras, obs_dim) float32 of the current frame; keeps its detections for the
        step's reward (module docstring)."""
        w, k = self.world, self.cfg.max_detections
        obs = np.zeros((w.num_cameras, self.obs_dim), np.float32)
        self._dets, self._all = [], []
        for c in range(w.num_cameras):
            every = w.detections_with_rays(c)
            self._all.append(every)
            # Stable sort on the score alone: the order never depends on truth ids.
            dets = sorted(every, key=lambda d: -d.confidence)[:k]
            self._dets.append(dets)
            row = head_features(w.head_state(c))
            for d in dets:
                row += slot_features(d)
            obs[c, :len(row)] = row
        return obs

    def _centred(self, c: int):
        """Camera ``c``'s detection nearest its image centre in the current frame, or None."""
        dets = self._all[c]
        return min(dets, key=lambda d: math.hypot(d.x_offset, d.y_offset)) if dets else None

    def _detection_truth(self) -> dict[str, tuple[int, ...]]:
        """Ground-truth id of each observed slot, camera by camera (metrics and tests only)."""
        return {self.world.camera_ids[c]: tuple(d.truth_id for d in dets)
                for c, dets in enumerate(self._dets)}
