"""The LEA's training env: the simulator's SingleCameraEnv seen through the LEA's own state
(eq. 1-4, ``state.network_input``), action grid (``action.ActionSpace``, Discrete) and reward
(``reward.lea_reward``).

Each discrete action becomes the sim env's low-level Box(4) action (pan/tilt/zoom rate fractions,
duration) with the same proportional pan/tilt speed the executor commands. A frame in which the
detector misses the focus target while it is still in view is handled as the executor handles it:
a short STAY (``miss_wait``), up to ``lost_after`` frames; still missing, or out of the picture,
the episode ends as lost. It ends as done at the observed done_confidence, and is truncated at
``max_steps`` decisions.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ptz_sim_node.env import OBS_INDEX, SingleCameraEnv

from .action import ActionConfig, ActionSpace
from .reward import RewardConfig, lea_reward
from .state import NETWORK_INPUT_HIGH, NETWORK_INPUT_LOW, Observation, StateBuilder


@dataclass(frozen=True)
class LeaEnvConfig:
    action: ActionConfig = field(default_factory=ActionConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    max_steps: int = 40          # decisions per episode (the task's step budget)
    lost_after: int = 3          # consecutive missed frames that end the episode
    miss_wait: float = 0.2       # s, the executor's wait on a missed frame
    # Starts: with this probability an episode begins after 1..random_start_actions random
    # actions (target still seen, still below done), so the policy also learns states that an
    # acquisition after a slew leaves it in (zoomed, off-centre), not only the wide first view.
    random_start_probability: float = 0.5
    random_start_actions: int = 3


def _no_reward(prev, info, action) -> float:
    return 0.0  # the wrapper computes lea_reward over the whole decision (waits included)


class LeaEnv(gym.Env):
    metadata = {'render_modes': []}

    def __init__(self, scenarios, cfg: LeaEnvConfig = LeaEnvConfig(), focus: str = 'in_view'):
        self.cfg = cfg
        self.space = ActionSpace(cfg.action)
        self.sim = SingleCameraEnv(scenarios=scenarios, reward_fn=_no_reward,
                                   max_steps=10 * cfg.max_steps * (cfg.lost_after + 1),
                                   duration_range=(min(cfg.miss_wait, cfg.action.durations[0]),
                                                   cfg.action.durations[-1]),
                                   focus=focus, done_confidence=cfg.reward.done_confidence)
        self.action_space = spaces.Discrete(self.space.n)
        self.observation_space = spaces.Box(NETWORK_INPUT_LOW, NETWORK_INPUT_HIGH, dtype=np.float32)
        self.builder = StateBuilder()

    def _observation(self, obs: np.ndarray, info: dict) -> Observation:
        det = info['focus_detection']
        zf = float(obs[OBS_INDEX['zoom']])
        if det is None:
            return Observation(visible=False, zoom_fraction=zf)
        return Observation(visible=True, x_offset=det.x_offset, y_offset=det.y_offset,
                           area=det.area_ratio, confidence=det.confidence,
                           truncated=det.truncated, zoom_fraction=zf)

    def _in_view(self) -> bool:
        w = self.sim.world
        return bool(w.view().in_view[self.sim.cam, w.target_ids.index(self.sim.focus_id)])

    def _vector(self, o: Observation) -> np.ndarray:
        return self.builder.build(o).network_input(self.space.durations[-1])

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        # Keep drawing until the first frame detects the focus: the LEA starts on a seen target.
        sim_seed = None if seed is None else int(seed)
        rng = self.np_random
        for _ in range(20):
            obs, info = self.sim.reset(seed=sim_seed, options=options)
            sim_seed = None
            if info['focus_detection'] is None:
                continue
            if rng.random() < self.cfg.random_start_probability:
                for _ in range(int(rng.integers(1, self.cfg.random_start_actions + 1))):
                    a = self.space.action(int(rng.integers(self.space.n)))
                    v = self.space.velocity(a, self.sim.world.head_state(self.sim.cam).hfov)
                    obs, info = self._sim_step(v.pan_fraction, v.tilt_fraction, v.zoom_fraction,
                                               v.duration)
                det = info['focus_detection']
                if det is None or det.confidence >= self.cfg.reward.done_confidence:
                    continue
            break
        self.builder.reset()
        self.steps = 0
        self.obs = self._observation(obs, info)
        self.start_confidence = self.obs.confidence
        return self._vector(self.obs), self._info(info)

    def _info(self, info: dict) -> dict:
        return {'confidence': info['confidence'], 'expected_confidence': info['expected_confidence'],
                'visible': info['visible'], 'steps': self.steps}

    def _sim_step(self, pan, tilt, zoom, duration):
        obs, _, _, _, info = self.sim.step(np.array([pan, tilt, zoom, duration], np.float32))
        return obs, info

    def step(self, index):
        action = self.space.action(int(index))
        hfov = self.sim.world.head_state(self.sim.cam).hfov
        v = self.space.velocity(action, hfov)
        obs, info = self._sim_step(v.pan_fraction, v.tilt_fraction, v.zoom_fraction, v.duration)
        elapsed = v.duration
        misses = 0
        while info['focus_detection'] is None and self._in_view() and misses < self.cfg.lost_after - 1:
            misses += 1
            obs, info = self._sim_step(0.0, 0.0, 0.0, self.cfg.miss_wait)
            elapsed += self.cfg.miss_wait
        self.builder.record(action)
        self.steps += 1
        new = self._observation(obs, info)
        reward, terminal = lea_reward(self.obs, new, elapsed, self.cfg.reward)
        self.obs = new
        truncated = not terminal and self.steps >= self.cfg.max_steps
        out = self._info(info)
        out['success'] = bool(new.visible and new.confidence >= self.cfg.reward.done_confidence)
        return self._vector(new), float(reward), bool(terminal), bool(truncated), out
