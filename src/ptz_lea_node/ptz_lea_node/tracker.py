"""Which detection of a frame is the LEA's target: the feature comparator and what it follows.

The executor (lea_node, evaluation) and the training env (``lea_env``) both find their target
with this one class, so a policy is trained on exactly the perception it will run with: the
assignment's appearance feature, bearing and distance to acquire it, then its own latest
feature and direction to follow it. Nothing here reads a detection's ``truth_id``.
"""
from __future__ import annotations

import dataclasses

from ptz_common.detection import Detection
from ptz_common.head import HeadState

from .comparator import FeatureComparator, Match, TargetQuery
from .task import TaskSpec


class TargetTracker:
    def __init__(self, comparator: FeatureComparator):
        self.comparator = comparator
        self.query: TargetQuery | None = None
        self.match: Match | None = None

    def start(self, spec: TaskSpec | None, head: HeadState) -> None:
        """Look for ``spec``'s target (None: look for nothing)."""
        self.match = None
        self.query = None if spec is None else TargetQuery(
            feature=spec.feature, bearing=spec.bearing, elevation=spec.elevation,
            class_name=spec.class_name, distance=spec.distance, origin=head.mount_position)

    def find(self, detections: list[Detection], head: HeadState) -> Match | None:
        """The target in this frame (None: not found); a match becomes what is followed."""
        if self.query is None:
            self.match = None
            return None
        self.match = self.comparator.find(self.query, detections, head.hfov)
        if self.match is not None:
            d = self.match.detection
            feature = d.feature if d.feature is not None else self.query.feature
            self.query = dataclasses.replace(self.query, bearing=d.bearing, elevation=d.elevation,
                                             track_id=d.track_id, tracking=True, feature=feature)
        return self.match

    def widen(self) -> None:
        """The target was lost: it may have moved since it was last seen, so acquire it again
        with the wider acquisition gate around where it was last seen."""
        if self.query is not None:
            self.query = dataclasses.replace(self.query, tracking=False)
