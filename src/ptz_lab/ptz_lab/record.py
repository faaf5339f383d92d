"""Record one episode on a ``World`` as the metrics read it (``metrics.EpisodeRecord``), ROS-free.

Every quantity is simulator truth, allowed for metrics and rewards only: nothing a planner,
executor or policy decides on may come from here.

The recorder is told about every frame the episode's World produced (``frame()`` after each
``World.advance``) and about each step's end (``step_end()``: a planner step, a joint MADDPG
step, a standalone LEA task's end); from those it keeps

- ``first[j]``: the best observed score of target j on the first frame some camera detected it
  (the initial confidence of eq. 17); None until then;
- ``best[j]``: the best observed score of target j on any frame so far;
- ``frame_coverage``: the coverage averaged over every frame instant of the episode (ACR_time);
- per step end: the coverage flags (some camera detects j in that frame, eq. 8's I_{j,t}), the
  success-rule flags (``World.enhanced()``, cumulative) and the simulated time.

The final confidence (eq. 18's C^enhance) of a detected target is what the episode leaves it
at: for a target the success rule confirmed, the best score it reached (it is processed and
need not stay in view); for any other, the best score some camera gives it in the last frame
(0 if none detects it then). It is the per-target quantity ``option_env``'s termination rule
averages, so a method that finds targets and then loses them is not credited with old scores.
"""
from __future__ import annotations

import numpy as np
from ptz_sim_node.world import World

from .metrics import EpisodeRecord


class EpisodeRecorder:
    def __init__(self, world: World):
        self.world = world
        m = world.num_targets
        self.start_time = float(world.time)
        self.first: list[float | None] = [None] * m
        self.best = np.zeros(m)
        self._covered: list[np.ndarray] = []
        self._enhanced: list[np.ndarray] = []
        self._times: list[float] = []
        self._seen_at = None
        if not m:
            raise ValueError(f'episode recorder: scenario {world.scenario.name!r} has no targets: '
                             f'no per-episode figure is defined for it')
        # ACR_time counts the frames from the episode's start (this one included) to its end.
        total, count, last = world.frame_coverage()
        self._coverage0 = (total - last, count - 1)
        self.frame()

    def frame(self) -> np.ndarray:
        """Take note of the World's current frame (idempotent within one frame); returns the
        best observed score per target in it (0 = not detected)."""
        w = self.world
        if not w.num_targets:
            return np.zeros(0)
        current = w.observed_confidence().max(axis=0)
        if self._seen_at != w.time:
            self._seen_at = w.time
            for j in np.flatnonzero(current > 0):
                if self.first[j] is None:
                    self.first[j] = float(current[j])
            self.best = np.maximum(self.best, current)
        return current

    def step_end(self) -> None:
        """A step ends on the current frame."""
        w = self.world
        self.frame()
        observed = w.observed_confidence() if w.num_targets else np.zeros((len(w.camera_ids), 0))
        self._covered.append((observed > 0).any(axis=0))
        self._enhanced.append(np.asarray(w.enhanced(), dtype=bool).copy())
        self._times.append(float(w.time))

    @property
    def steps(self) -> int:
        return len(self._times)

    @property
    def last_step_time(self) -> float | None:
        """Simulated time of the last step end, None before the first."""
        return self._times[-1] if self._times else None

    def final_confidence(self) -> tuple:
        """Eq. 18's per-target C^enhance now (module docstring); None for never-detected targets."""
        w = self.world
        if not w.num_targets:
            return ()
        current = w.observed_confidence().max(axis=0)
        enhanced = np.asarray(w.enhanced(), dtype=bool)
        return tuple(None if f is None else float(self.best[j] if enhanced[j] else current[j])
                     for j, f in enumerate(self.first))

    def record(self) -> EpisodeRecord:
        """The episode so far; raises ValueError before the first step end or without targets."""
        if not self._times:
            raise ValueError('episode recorder: no step has ended yet')
        return EpisodeRecord(covered=np.array(self._covered), enhanced=np.array(self._enhanced),
                             initial_confidence=tuple(self.first),
                             final_confidence=self.final_confidence(),
                             step_times=np.array(self._times), start_time=self.start_time,
                             frame_coverage=self.frame_coverage())

    def frame_coverage(self) -> float:
        """ACR_time of the episode so far: the coverage averaged over every frame instant from
        its start on, the same clock for every method."""
        total, count, _ = self.world.frame_coverage()
        return (total - self._coverage0[0]) / (count - self._coverage0[1])
