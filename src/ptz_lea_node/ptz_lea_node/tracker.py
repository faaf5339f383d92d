"""Which detection of a frame is the LEA's target: the feature comparator and what it follows.

The executor (lea_node, evaluation) and the training env (``lea_env``) both find their target
with this one class, so a policy is trained on exactly the perception it will run with: the
assignment's appearance feature, bearing and distance to acquire it, then its own latest
feature and direction, carried on by the target's apparent motion, to follow it. Nothing here
reads a detection's ``truth_id``.
"""
from __future__ import annotations

import dataclasses
import math

from ptz_common.angles import wrap
from ptz_common.detection import Detection
from ptz_common.head import HeadState

from .comparator import FeatureComparator, Match, TargetQuery
from .task import TaskSpec

# The target's apparent motion (world bearing and elevation rates) is estimated
# from consecutive sightings at least MIN_GAP s apart, smoothed with weight SMOOTHING on the new
# estimate, and extrapolated at most MAX_PREDICT s past the last sighting: a person walking or a
# vehicle crossing the view leaves the narrow gate of "where it was last seen" within a second.
MIN_GAP = 0.1
SMOOTHING = 0.6
MAX_PREDICT = 3.0


@dataclasses.dataclass
class _Sighting:
    stamp: float
    bearing: float
    elevation: float
    rate_b: float = 0.0      # rad/s
    rate_e: float = 0.0      # rad/s


class TargetTracker:
    def __init__(self, comparator: FeatureComparator):
        self.comparator = comparator
        self.query: TargetQuery | None = None
        self.match: Match | None = None
        self._last: _Sighting | None = None

    def start(self, spec: TaskSpec | None, head: HeadState) -> None:
        """Look for ``spec``'s target (None: look for nothing)."""
        self.match = None
        self._last = None
        self.query = None if spec is None else TargetQuery(
            feature=spec.feature, bearing=spec.bearing, elevation=spec.elevation,
            class_name=spec.class_name, distance=spec.distance, origin=head.mount_position)

    def predict(self, now: float) -> TargetQuery | None:
        """The query with the direction the target's motion gives for ``now``, and its age; the
        plain query before the target has been seen."""
        q, last = self.query, self._last
        if q is None or last is None:
            return q
        age = max(now - last.stamp, 0.0)
        dt = min(age, MAX_PREDICT)
        return dataclasses.replace(q, bearing=wrap(last.bearing + last.rate_b * dt),
                                   elevation=last.elevation + last.rate_e * dt, age=age)

    def find(self, detections: list[Detection], head: HeadState) -> Match | None:
        """The target in this frame (None: not found); a match becomes what is followed."""
        if self.query is None:
            self.match = None
            return None
        self.match = self.comparator.find(self.predict(head.stamp), detections, head.hfov)
        if self.match is not None:
            d = self.match.detection
            feature = d.feature if d.feature is not None else self.query.feature
            self._observe(head.stamp, d.bearing, d.elevation)
            # Once seen, the assignment's range no longer gates: the target may have moved
            # along the line of sight, and a foot point at a grazing angle is a poor range.
            self.query = dataclasses.replace(self.query, bearing=d.bearing, elevation=d.elevation,
                                             distance=math.nan, track_id=d.track_id,
                                             tracking=True, feature=feature, age=0.0)
        return self.match

    def peek(self, detections: list[Detection], head: HeadState) -> Match | None:
        """The target in this frame as ``find`` would match it, changing nothing followed (a
        frame between decisions only feeds the success rule)."""
        if self.query is None:
            return None
        return self.comparator.find(self.predict(head.stamp), detections, head.hfov)

    def _observe(self, stamp: float, bearing: float, elevation: float) -> None:
        last = self._last
        new = _Sighting(stamp, bearing, elevation)
        if last is not None:
            gap = stamp - last.stamp
            if gap < MIN_GAP:       # too close in time to tell motion from box jitter
                new.rate_b, new.rate_e = last.rate_b, last.rate_e
            else:
                a = SMOOTHING
                new.rate_b = a * wrap(bearing - last.bearing) / gap + (1 - a) * last.rate_b
                new.rate_e = a * (elevation - last.elevation) / gap + (1 - a) * last.rate_e
        self._last = new

    def apparent_rate(self) -> tuple[float, float]:
        """(bearing, elevation) rad/s the target was last seen moving at; (0, 0) until it has
        been followed over two sightings or once it is no longer followed."""
        if self._last is None or self.query is None or not self.query.tracking:
            return 0.0, 0.0
        return self._last.rate_b, self._last.rate_e

    def widen(self) -> None:
        """The target was lost: it may have moved since it was last seen, so acquire it again
        with the wider acquisition gate around where its motion takes it."""
        if self.query is not None:
            self.query = dataclasses.replace(self.query, tracking=False)
