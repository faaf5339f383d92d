"""The evaluation's ``lea_only`` method: no planner at all. Every camera's LEA runs in its
standalone mode from the start, as lea_node does when no GPA is heard: it enhances the
lowest-confidence detection it has not handled yet, holds the enhanced view for
``standalone_hold``, returns to its wide home view and picks again. ROS-free.

The LEAs are the same runtime, executor and shipped policy as every other method's
(``config.make_runtime`` from the same ``LeaNodeConfig``, with standalone mode on and a
timeout of one frame: no planner will ever speak). The loop is ``option_env``'s, without the
planner: each camera looks at a frame when its runtime can act on it (the end of a velocity
command plus settle time, else every frame, because a standalone LEA that is idle or holding
watches every frame). A *step*, for AS and the per-step metrics, ends whenever some camera's
task ends (DONE, LOST or FAILED), the event that ends a planner step elsewhere. Episodes end
when every target is enhanced (the success rule) or after ``max_episode_time``. Truth (the
World's confidence, the success rule) goes only into the ``EpisodeRecorder``.
"""
from __future__ import annotations

import dataclasses
import math

from ptz_lea_node.config import LeaNodeConfig, make_runtime
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.policies import make_policy
from ptz_lea_node.runtime import STAMP_TOLERANCE
from ptz_lea_node.task import TERMINAL
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.world import World

from . import lea_on_world as sa
from .metrics import EpisodeRecord
from .record import EpisodeRecorder


class LeaOnlyRunner:
    def __init__(self, lea: LeaNodeConfig = LeaNodeConfig(), features: bool = True,
                 max_episode_time: float = 60.0):
        if not max_episode_time > 0:
            raise ValueError(f'max_episode_time must be > 0, got {max_episode_time}')
        self.lea = lea
        self.space = lea.action_space()
        self.features = FeatureExtractor(lea.feature_config()) if features else None
        self.max_episode_time = max_episode_time
        self._policies: list = []

    def _policy(self, c: int):
        while len(self._policies) <= c:
            cfg = self.lea
            self._policies.append(make_policy(cfg.policy, self.space, cfg.policy_weights or None,
                                              cfg.rule_zoom_time))
        return self._policies[c]

    def play(self, scenario: Scenario, world_seed: int) -> EpisodeRecord:
        w = World(scenario, seed=int(world_seed))
        cfg = dataclasses.replace(self.lea, standalone=True, standalone_timeout=scenario.dt)
        cfg.validate()
        runtimes = [make_runtime(cfg, cid, self._policy(c), self.space, now=w.time)
                    for c, cid in enumerate(w.camera_ids)]
        rec = EpisodeRecorder(w)
        end = w.time + self.max_episode_time
        due = [w.time] * len(runtimes)
        was_terminal = [False] * len(runtimes)
        while True:
            t = min(due) if due else math.inf
            if t > end + STAMP_TOLERANCE:
                break
            if t > w.time:
                w.advance(t - w.time)
                rec.frame()
            task_ended = False
            frame_cache: dict[int, list] = {}
            for c, rt in enumerate(runtimes):
                if due[c] > w.time + STAMP_TOLERANCE:
                    continue
                now = w.time
                rt.on_state(w.head_state(c))
                if c not in frame_cache:
                    frame_cache[c] = sa.frame_detections(w, c, self.features)
                for cmd in rt.on_frame(now, frame_cache[c], now).commands:
                    w.command(c, cmd)
                terminal = rt.lea.state in TERMINAL
                task_ended |= terminal and not was_terminal[c]
                was_terminal[c] = terminal
                nxt = rt.wait_until()
                due[c] = nxt if nxt is not None and nxt > now + STAMP_TOLERANCE else now + scenario.dt
            if task_ended:
                rec.step_end()
                if w.num_targets and bool(w.enhanced().all()):
                    return rec.record()
        if rec.last_step_time is None or rec.last_step_time < w.time:
            rec.step_end()
        return rec.record()
