"""The evaluation's ``lea_only`` method: no planner at all. Every camera's LEA runs in its
standalone mode from the start, as lea_node does when no GPA is heard: it enhances the
lowest-confidence detection it has not handled yet, holds the enhanced view for
``standalone_hold``, returns to its wide home view and picks again. ROS-free.

The LEAs are the same runtime, executor and shipped policy as every other method's
(``config.make_runtime`` from the same ``LeaNodeConfig``, with standalone mode on and a
timeout of one frame: no planner will ever speak), on the same loop
(``lea_on_world.LeaScheduler``: every camera sees every frame of its clock), without the
planner. A *step*, for AS and the per-step metrics, ends whenever some camera's task ends
(DONE, LOST or FAILED), the event that ends a planner step elsewhere. Episodes end on the
frame every target is enhanced (the success rule; that frame ends a step too) or after
``max_episode_time``. Truth (the
World's confidence, the success rule) goes only into the ``EpisodeRecorder``.
"""
from __future__ import annotations

import dataclasses

from ptz_lea_node.config import LeaNodeConfig, make_runtime
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.policies import make_policy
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
        # No planner will ever speak: standalone from the first frame after start.
        cfg = dataclasses.replace(self.lea, standalone=True,
                                  standalone_timeout=1.0 / float(w.frame_rates.max()))
        cfg.validate()
        runtimes = [make_runtime(cfg, cid, self._policy(c), self.space, now=w.time)
                    for c, cid in enumerate(w.camera_ids)]
        sched = sa.LeaScheduler(w, runtimes, self.features)
        rec = EpisodeRecorder(w)
        end = w.time + self.max_episode_time
        was_terminal = [False] * len(runtimes)
        cams = list(range(len(runtimes)))
        while cams is not None:
            task_ended = False
            for c in cams:
                sched.present(c)
                terminal = runtimes[c].lea.state in TERMINAL
                task_ended |= terminal and not was_terminal[c]
                was_terminal[c] = terminal
            done = bool(w.enhanced().all())
            if task_ended or done:
                rec.step_end()
                if done:
                    return rec.record()
            cams = sched.next_frame(end)
            if cams is not None:
                rec.frame()
        if rec.last_step_time is None or rec.last_step_time < w.time:
            rec.step_end()
        return rec.record()
