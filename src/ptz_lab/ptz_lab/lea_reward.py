"""LEA reward from confidence, centring and size (paper section 3.2).

Shaped as a potential difference, r = gamma * phi(s') - phi(s) + terminal terms, with

    phi = w_conf * c + w_center * (1 - 2 * max(|x|, |y|)) + w_size * min(sqrt(area) / s*, 1)

so it pays for raising the confidence, for bringing the box to the centre and for making it
larger up to the size s* at which the detector is sure, while the optimal policy is that of the
terminal reward alone (Ng et al. 1999): a bonus when the task is done (the success rule,
``ptz_common.success``: the caller keeps the streak and says when it is confirmed), a penalty
when the target leaves the view or when the rule confirms a distractor instead of the target
(the caller knows from simulator truth: rewards are one of the two places truth may serve), and
a small cost per second so short episodes win.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ptz_lea_node.state import Observation


@dataclass(frozen=True)
class RewardConfig:
    w_confidence: float = 1.0        # weight of the detector confidence in phi
    w_center: float = 0.3            # weight of the centring term in phi
    w_size: float = 0.3              # weight of the size term in phi
    target_size: float = 0.25        # s*: sqrt(area) beyond which size earns nothing more
    done_bonus: float = 2.0          # paid once when the success rule confirms the target
    lost_penalty: float = 1.0        # paid when the target leaves the view, or a distractor is confirmed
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
               cfg: RewardConfig = RewardConfig(), done: bool = False,
               wrong_target: bool = False) -> tuple[float, bool]:
    """(reward, terminal) for one step from ``prev`` to ``obs`` taking ``duration`` seconds.
    ``done``: the success rule confirmed the followed detection on this frame; ``wrong_target``:
    that detection is not the assigned target (a failure, paid like a loss)."""
    won = done and not wrong_target
    lost = (prev.visible and not obs.visible) or (done and wrong_target)
    # A terminal state's potential is defined as 0 so that shaping adds nothing to it.
    nxt = 0.0 if (won or lost) else potential(obs, cfg)
    r = cfg.gamma * nxt - potential(prev, cfg)
    r -= cfg.step_cost + cfg.time_cost * duration
    if won:
        r += cfg.done_bonus
    if lost:
        r -= cfg.lost_penalty
    return r, won or lost
