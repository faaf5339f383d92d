"""Standalone mode: an LEA that hears no Global Planner enhances what it sees by itself.

It picks the lowest-confidence detection in view that is still below success_threshold and that
it has not already handled, enhances it, holds the enhanced view for a moment, returns to its
home view (the wide view it had when standalone mode began) and picks the next one. Handled
targets are remembered by world direction (and appearance when features exist) so that the
same target is not picked again after the head comes back.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ptz_common.angles import angle_between
from ptz_common.detection import NO_ID, Detection
from ptz_common.head import HeadState

from .features import similarity
from .task import TaskSpec


@dataclass(frozen=True)
class StandaloneConfig:
    timeout: float = 5.0            # s without any AssignmentArray before standalone mode starts
    hold: float = 2.0               # s an enhanced (or abandoned) view is kept before moving on
    success_threshold: float = 0.9
    same_angle: float = 0.02        # rad: a detection this close to a handled target is that one
    same_appearance: float = 0.8    # cosine above which features say "same target"
    max_remembered: int = 256

    def validate(self) -> None:
        if self.timeout <= 0 or self.hold < 0:
            raise ValueError(f'standalone timeout must be > 0 and hold >= 0, got '
                             f'{self.timeout} and {self.hold}')


class StandalonePicker:
    def __init__(self, cfg: StandaloneConfig = StandaloneConfig()):
        cfg.validate()
        self.cfg = cfg
        self.handled: list[tuple[float, float, object]] = []

    def remember(self, bearing: float, elevation: float, feature=None) -> None:
        if math.isfinite(bearing) and math.isfinite(elevation):
            self.handled.append((bearing, elevation, feature))
            del self.handled[:-self.cfg.max_remembered]

    def is_handled(self, det: Detection) -> bool:
        for b, e, f in self.handled:
            if math.isfinite(det.bearing) and angle_between(b, e, det.bearing, det.elevation) <= \
                    self.cfg.same_angle:
                if f is None or det.feature is None or \
                        similarity(f, det.feature) >= self.cfg.same_appearance:
                    return True
        return False

    def pick(self, detections: list[Detection]) -> Detection | None:
        todo = [d for d in detections
                if d.confidence < self.cfg.success_threshold and not self.is_handled(d)]
        return min(todo, key=lambda d: d.confidence) if todo else None

    @staticmethod
    def spec_for(det: Detection, decision_step: int = 0, head: HeadState | None = None) -> TaskSpec:
        """The task for a picked detection. Without a planner there is no fused distance: the
        LEA's own estimate is the mount-to-foot distance of the detection's ground point (none
        for a box cut by the bottom border), which policies reading it (inputs 'v2') were
        trained with from the planner."""
        distance = math.nan
        if det.ground is not None and head is not None:
            distance = math.dist(det.ground, head.mount_position)
        return TaskSpec(target_id=NO_ID, decision_step=decision_step, feature=det.feature,
                        bearing=det.bearing, elevation=det.elevation, distance=distance,
                        class_name=det.class_name)
