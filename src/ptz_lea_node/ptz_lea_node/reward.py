"""LEA reward from confidence, centring and size (paper section 3.2).

Shaped as a potential difference, r = gamma * phi(s') - phi(s) + terminal terms, with

    phi = w_conf * c + w_center * (1 - 2 * max(|x|, |y|)) + w_size * min(sqrt(area) / s*, 1)

so it pays for raising the confidence, for bringing the box to the centre and for making it
larger up to the size s* at which the detector is sure, while the optimal policy is that of the
terminal reward alone (Ng et al. 1999): a bonus when the confidence reaches done_confidence, a
penalty when the target leaves the view, and a small cost per second so short episodes win.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .state import Observation


@dataclass(frozen=True)
class RewardConfig:
    w_confidence: float = 1.0        # weight of the detector confidence in phi
    w_center: float = 0.3            # weight of the centring term in phi
    w_size: float = 0.3              # weight of the size term in phi
    target_size: float = 0.25        # s*: sqrt(area) beyond which size earns nothing more
    done_confidence: float = 0.9     # the paper's VERA threshold
    done_bonus: float = 2.0          # paid once when c >= done_confidence
    lost_penalty: float = 1.0        # paid when the target leaves the view
    time_cost: float = 0.02          # per second of action duration
    step_cost: float = 0.02          # per decision
    gamma: float = 0.95              # must equal the learner's discount for exact shaping


def potential(obs: Observation, cfg: RewardConfig) -> float:
    if not obs.visible:
        return 0.0
    center = 1.0 - 2.0 * max(abs(obs.x_offset), abs(obs.y_offset))
    size = min(math.sqrt(max(obs.area, 0.0)) / cfg.target_size, 1.0)
    return cfg.w_confidence * obs.confidence + cfg.w_center * center + cfg.w_size * size


def lea_reward(prev: Observation, obs: Observation, duration: float,
               cfg: RewardConfig = RewardConfig()) -> tuple[float, bool]:
    """(reward, terminal) for one step from ``prev`` to ``obs`` taking ``duration`` seconds."""
    done = obs.visible and obs.confidence >= cfg.done_confidence
    lost = prev.visible and not obs.visible
    # A terminal state's potential is defined as 0 so that shaping adds nothing to it.
    nxt = 0.0 if (done or lost) else potential(obs, cfg)
    r = cfg.gamma * nxt - potential(prev, cfg)
    r -= cfg.step_cost + cfg.time_cost * duration
    if done:
        r += cfg.done_bonus
    if lost:
        r -= cfg.lost_penalty
    return r, done or lost
