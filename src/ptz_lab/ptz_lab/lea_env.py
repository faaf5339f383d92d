"""The LEA's training env: one camera of a simulated scenario seen exactly as the executor sees
it, with the LEA's state (eq. 1-4, ``state.network_input``), action and reward.

What the policy gets is built the way ``LocalExecutor`` builds it in lea_node and evaluation:

- an **assignment** as a planner would send it (``lea_cases``: the target's bearing and elevation
  plus Gaussian noise, its distance, the appearance feature of its crop in the starting view);
- each **frame** is the simulator's detections with world rays and appearance features from the
  rendered image (``lea_on_world.frame_detections``, the evaluation's own frames);
- the target is **found** by ``tracker.TargetTracker`` (the feature comparator on the
  assignment's feature, bearing and distance, then on its own latest view), never by truth id;
  "in view" means "the comparator found it";
- **timing** as the runtime decides: a velocity command, then the frame at its end plus
  ``settle_time`` with the head still; a frame without the target is waited out with a STAY of
  ``miss_wait`` (the executor's wait), up to ``lost_after`` frames, then the episode ends lost;
- **done** is the success rule (``ptz_common.success``) on the followed detection's observed
  confidence over every frame of the camera's clock: the frames between decisions are watched
  as ``LocalExecutor.watch`` does (matched by position, not rendered), and if the rule holds on
  one the head stops there and the episode ends.

Simulator truth serves three things only, each marked where it is used: drawing the task (which
target, and the assignment a planner would build for it), the reward (a rule confirmed on a
distractor is a failure, not a success) and the metrics in ``info`` (success, expected
confidence). The observation never reads it.

Actions: ``action_mode='discrete'``: Discrete(types x durations), the DQN's grid;
``'hybrid'``: Tuple(Discrete(types), Box(1) u in [-1, 1]), P-DQN's (type, duration) with the
duration u on ``action.DurationScale``'s log scale over [shortest, longest grid duration].
"""
from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from ptz_common.command import HeadCommand
from ptz_common.detection import Detection
from ptz_common.success import CONFIRM_FRAMES, DONE_CONFIDENCE, SuccessRule
from ptz_lea_node.action import (NUM_TYPES, ActionConfig, ActionSpace, ActionType, DurationScale,
                                 LeaAction)
from ptz_lea_node.comparator import ComparatorConfig, FeatureComparator
from ptz_lea_node.features import FeatureConfig, FeatureExtractor
from ptz_lea_node.runtime import STAMP_TOLERANCE
from ptz_lea_node.state import (NETWORK_INPUT_HIGH, NETWORK_INPUT_LOW, Observation, StateBuilder,
                                zoom_fraction)
from ptz_lea_node.task import TaskSpec
from ptz_lea_node.tracker import TargetTracker

from .lea_cases import CaseConfig, target_feature
from .lea_on_world import frame_detections
from .lea_reward import RewardConfig, lea_reward
from .sim_env import SingleCameraEnv

ACTION_MODES = ('discrete', 'hybrid')


@dataclass(frozen=True)
class LeaEnvConfig:
    action: ActionConfig = field(default_factory=ActionConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    comparator: ComparatorConfig = field(default_factory=ComparatorConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    cases: CaseConfig = field(default_factory=CaseConfig)   # the assignment's bearing noise
    action_mode: str = 'discrete'    # 'discrete' (DQN grid) | 'hybrid' (P-DQN type + duration)
    success_threshold: float = DONE_CONFIDENCE   # success rule threshold
    confirm_frames: int = CONFIRM_FRAMES       # success rule: consecutive frames at it
    max_steps: int = 40          # decisions per episode (the task's step budget)
    lost_after: int = 3          # consecutive missed frames that end the episode
    miss_wait: float = 0.2       # s, the executor's wait on a missed frame
    settle_time: float = 0.2     # s after a command's end before the frame is decided on
    still_timeout: float = 2.0   # s to wait beyond settle_time for a head that still moves
    render_features: bool = True  # False: frames without features (comparator on position only)
    # Starts: with this probability an episode begins after 1..random_start_actions random
    # actions (target still followed), so the policy also learns states that an acquisition
    # after a slew leaves it in (zoomed, off-centre), not only the wide first view.
    random_start_probability: float = 0.5
    random_start_actions: int = 3

    @property
    def rule(self) -> SuccessRule:
        return SuccessRule(self.success_threshold, self.confirm_frames)


class LeaEnv(gym.Env):
    metadata = {'render_modes': []}

    def __init__(self, scenarios, cfg: LeaEnvConfig = LeaEnvConfig(), focus: str = 'in_view'):
        if cfg.action_mode not in ACTION_MODES:
            raise ValueError(f'action_mode {cfg.action_mode!r} is not one of {ACTION_MODES}')
        self.cfg = cfg
        self.rule = cfg.rule
        self.space = ActionSpace(cfg.action)
        self.d_min, self.d_max = self.space.durations[0], self.space.durations[-1]
        self.scale = DurationScale(self.d_min, self.d_max)
        # The sim env draws scenarios, cameras and focus targets (the task); its own step and
        # observation are not used: the LEA commands the World and perceives it itself.
        self.sim = SingleCameraEnv(scenarios=scenarios, focus=focus,
                                   success_threshold=cfg.success_threshold,
                                   duration_range=(min(cfg.miss_wait, self.d_min), self.d_max))
        if cfg.action_mode == 'discrete':
            self.action_space = spaces.Discrete(self.space.n)
        else:
            self.action_space = spaces.Tuple((
                spaces.Discrete(NUM_TYPES),
                spaces.Box(-1.0, 1.0, (1,), np.float32)))
        self.observation_space = spaces.Box(NETWORK_INPUT_LOW, NETWORK_INPUT_HIGH, dtype=np.float32)
        self.builder = StateBuilder()
        self.tracker = TargetTracker(FeatureComparator(cfg.comparator))
        self.features = FeatureExtractor(cfg.features) if cfg.render_features else None

    # ---- perception, as the executor's ---------------------------------------------------
    def _frame(self) -> list[Detection]:
        return frame_detections(self.sim.world, self.sim.cam, self.features)

    def _perceive(self) -> tuple[Observation, Detection | None]:
        head = self.sim.world.head_state(self.sim.cam)
        match = self.tracker.find(self._frame(), head)
        det = match.detection if match is not None else None
        return Observation.from_detection(det, zoom_fraction(head.zoom, head.zoom_limits)), det

    def _decision_frame(self) -> tuple[Observation, Detection | None]:
        """The frame the runtime decides on, perceived and counted for the success rule."""
        new, det = self._perceive()
        self.streak = int(self.rule.update(self.streak, new.confidence))
        return new, det

    def _vector(self, o: Observation) -> np.ndarray:
        self.state = self.builder.build(o)     # the LeaState behind the observation (tests, tools)
        return self.state.network_input(self.d_max)

    def _assignment(self, rng: np.random.Generator) -> TaskSpec:
        """The planner's assignment for the drawn focus target. Simulator truth builds it, as
        ``lea_cases`` does for evaluation: it is the planner's input, not an LEA decision."""
        w, c, c_cfg = self.sim.world, self.sim.cam, self.cfg.cases
        tid = self.sim.focus_id
        b, e = w.bearing_to(c, w.target_center(tid))
        dist = float(np.linalg.norm(w.target_center(tid) - w.cam.position[c]))
        nb, ne = rng.standard_normal(2)
        feature = target_feature(w, c, tid, self.features) if self.features is not None else None
        return TaskSpec(target_id=tid, feature=feature, bearing=b + c_cfg.bearing_noise * nb,
                        elevation=e + c_cfg.elevation_noise * ne, distance=dist)

    # ---- acting, as the runtime times it -------------------------------------------------
    def _command(self, action: LeaAction, watch: bool = True):
        """One velocity-with-duration command, then the camera's frames up to the one the
        runtime decides on (the first at end + settle with the head still, or at
        ``still_timeout``), which the caller perceives. Frames before it are watched, as
        ``LocalExecutor.watch`` does: with ``watch`` they feed the success rule, and if it holds
        on one the head stops there. Returns (simulated seconds it took, (Observation,
        Detection) of the frame the rule held on, or None)."""
        w, c = self.sim.world, self.sim.cam
        head = w.head_state(c)
        pr, tr, zr = self.space.velocity(action, head.hfov).rates(head, self.tracker.apparent_rate())
        t0 = w.time
        w.command(c, HeadCommand.velocity(pr, tr, zr, action.duration))
        ready = t0 + action.duration + self.cfg.settle_time - STAMP_TOLERANCE
        limit = ready + self.cfg.still_timeout
        while True:
            w.advance(w.next_frame_time(c) - w.time)
            head = w.head_state(c)
            if w.time >= ready and (not head.moving or w.time >= limit):
                return w.time - t0, None
            if not watch:
                continue
            match = self.tracker.peek(frame_detections(w, c, None), head)
            conf = match.detection.confidence if match is not None else 0.0
            self.streak = int(self.rule.update(self.streak, conf))
            if match is not None and self.rule.confirmed(self.streak):
                w.command(c, HeadCommand.stop())
                obs = Observation.from_detection(match.detection, zoom_fraction(head.zoom, head.zoom_limits))
                return w.time - t0, (obs, match.detection)

    def _to_action(self, action) -> LeaAction:
        if self.cfg.action_mode == 'discrete':
            return self.space.action(int(action))
        kind, u = action
        d = float(self.scale.seconds(np.asarray(u, dtype=np.float64).reshape(-1)[0]))
        return LeaAction(ActionType(int(kind)), d)

    def _random_action(self, rng: np.random.Generator) -> LeaAction:
        if self.cfg.action_mode == 'discrete':
            return self.space.action(int(rng.integers(self.space.n)))
        return LeaAction(ActionType(int(rng.integers(NUM_TYPES))),
                         float(self.scale.seconds(rng.uniform(-1.0, 1.0))))

    # ---- gymnasium -----------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        sim_seed = None if seed is None else int(seed)
        rng = self.np_random
        for _ in range(20):
            self.sim.reset(seed=sim_seed, options=options)
            sim_seed = None
            head = self.sim.world.head_state(self.sim.cam)
            self.tracker.start(self._assignment(rng), head)
            obs, det = self._perceive()
            if det is None:
                continue   # the comparator does not find it on the first frame: draw again
            if rng.random() < self.cfg.random_start_probability:
                for _ in range(int(rng.integers(1, self.cfg.random_start_actions + 1))):
                    self._command(self._random_action(rng), watch=False)
                    obs, det = self._perceive()
                    if det is None:
                        break
                if det is None:
                    continue
            break
        self.builder.reset()
        self.steps = 0
        self.streak = int(self.rule.update(0, obs.confidence))
        self.obs = obs
        self.start_confidence = obs.confidence
        return self._vector(obs), self._info(det, False)

    def _info(self, det: Detection | None, confirmed: bool) -> dict:
        # Truth, for metrics only: whether the followed detection is the assigned target, and
        # the simulator's noise-free confidence of the target in this camera.
        w, c = self.sim.world, self.sim.cam
        right = det is not None and det.truth_id == self.sim.focus_id
        expected = float(w.expected_confidence(c)[w.target_ids.index(self.sim.focus_id)])
        return {'confidence': self.obs.confidence, 'expected_confidence': expected,
                'visible': self.obs.visible, 'steps': self.steps, 'streak': self.streak,
                'success': bool(confirmed and right), 'wrong_target': bool(confirmed and not right)}

    def step(self, action):
        act = self._to_action(action)
        elapsed, early = self._command(act)
        new, det = early if early is not None else self._decision_frame()
        misses = 0
        while early is None and det is None and misses < self.cfg.lost_after - 1:
            misses += 1
            took, early = self._command(LeaAction(ActionType.STAY, self.cfg.miss_wait))
            elapsed += took
            new, det = early if early is not None else self._decision_frame()
        self.builder.record(act)
        self.steps += 1
        confirmed = bool(det is not None and self.rule.confirmed(self.streak))
        # Truth in the reward only: a rule confirmed on a distractor is paid as a failure.
        wrong = confirmed and det.truth_id != self.sim.focus_id
        reward, terminal = lea_reward(self.obs, new, elapsed, self.cfg.reward, done=confirmed,
                                      wrong_target=wrong)
        self.obs = new
        truncated = not terminal and self.steps >= self.cfg.max_steps
        return self._vector(new), float(reward), bool(terminal), bool(truncated), \
            self._info(det, confirmed)
