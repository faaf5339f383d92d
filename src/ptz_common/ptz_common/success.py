"""The one success rule of the workspace: when a target counts as visually enhanced.

A target is enhanced when its *observed* detector confidence is >= ``success_threshold`` (0.9, the
paper's VERA threshold) on ``confirm_frames`` consecutive frames of one camera. The LEA's DONE,
the simulator's VERA and SimMetrics, the envs' termination and every evaluation decide with it.
Frame noise is correlated in time (the simulator draws it AR(1)), so a policy cannot win by
waiting for a lucky frame: it has to hold a view that scores >= 0.9 frame after frame.

The two values have these names everywhere (node parameters, configs, JSON) and are checked
here only: every config that carries them builds a ``SuccessRule``. Frames are those of the
simulator's frame clock (``World``, one per camera at its ``frame_rate``) or of the camera.

``streak`` counts the consecutive qualifying frames; it works on Python numbers and on numpy
arrays of any shape (the simulator keeps one per camera-target pair). The noise-free variant,
reported beside it and never instead of it, is the same rule fed the expected confidence.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DONE_CONFIDENCE = 0.9      # the paper's VERA threshold
CONFIRM_FRAMES = 3


@dataclass(frozen=True)
class SuccessRule:
    success_threshold: float = DONE_CONFIDENCE   # observed confidence a frame must reach
    confirm_frames: int = CONFIRM_FRAMES  # consecutive frames of one camera that must reach it

    def __post_init__(self):
        if not 0.0 < self.success_threshold <= 1.0:
            raise ValueError(f'success rule: success_threshold must be in (0, 1], got {self.success_threshold}')
        if isinstance(self.confirm_frames, bool) or not isinstance(self.confirm_frames, int) \
                or self.confirm_frames < 1:
            raise ValueError(f'success rule: confirm_frames must be an integer >= 1, '
                             f'got {self.confirm_frames!r}')

    def update(self, streak, confidence):
        """The streak after one more frame scoring ``confidence`` (0 when not detected)."""
        if isinstance(streak, (int, float)) and isinstance(confidence, (int, float)):
            return int(streak) + 1 if confidence >= self.success_threshold else 0
        return np.where(np.asarray(confidence) >= self.success_threshold, np.asarray(streak) + 1, 0)

    def confirmed(self, streak):
        """Whether a streak counts as enhanced."""
        if isinstance(streak, (int, float)):
            return streak >= self.confirm_frames
        return np.asarray(streak) >= self.confirm_frames


DEFAULT_RULE = SuccessRule()
