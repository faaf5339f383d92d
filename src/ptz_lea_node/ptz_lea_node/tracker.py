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

from ptz_common.angles import bearing_to_point, wrap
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
# Before the first sighting, the assignment's fused position moves on at its velocity from the
# decision's stamp, for at most MAX_LEAD s (a path turns; a guess further out is no better than
# searching), and the acquisition gate grows with the time since the stamp by the velocity's
# error (ComparatorConfig.route_gate_growth, less than after losing a target it followed). A slew
# to a target 50 deg away takes 5 s at 10 deg/s, in which a walker 80 m off moves 6 deg and a car
# 25 deg: the assignment's bearing alone misses both.
# LEAD_ITERATIONS fixed-point steps (slew time -> predicted bearing -> slew time) from t = 0
# converge on the first intercept at the ratio of the target's angular speed to the pan rate.
MAX_LEAD = 12.0
LEAD_ITERATIONS = 8


@dataclasses.dataclass
class _Sighting:
    stamp: float
    bearing: float
    elevation: float
    rate_b: float = 0.0      # rad/s
    rate_e: float = 0.0      # rad/s
    gap: float = 0.0         # s since the previous sighting


class TargetTracker:
    def __init__(self, comparator: FeatureComparator):
        self.comparator = comparator
        self.query: TargetQuery | None = None
        self.match: Match | None = None
        self._last: _Sighting | None = None
        self._route: tuple | None = None    # (aim point xyz, velocity xy, stamp) of the assignment
        self._confirmed: TargetTracker | None = None   # what the last task confirmed (see start)

    def start(self, spec: TaskSpec | None, head: HeadState,
              confirmed: TargetTracker | None = None) -> None:
        """Look for ``spec``'s target (None: look for nothing). ``confirmed``: the tracker of
        the task just confirmed DONE on another target. Until this target is first seen, the
        detection that tracker follows is not a candidate: the success rule has just said it is
        the other target, and a neighbour a degree or two off in bearing and range would
        otherwise pass the acquisition gates and be "enhanced" at once in the other's place."""
        self.match = None
        self._last = None
        self._route = None
        self._confirmed = confirmed
        self.query = None if spec is None else TargetQuery(
            feature=spec.feature, bearing=spec.bearing, elevation=spec.elevation,
            class_name=spec.class_name, distance=spec.distance, origin=head.mount_position)
        if (spec is not None and spec.has_bearing and math.isfinite(spec.stamp)
                and math.isfinite(spec.distance) and spec.distance > 0):
            # The point the assignment aims at (its box centre), from the mount's optical centre.
            ox, oy, oz = head.mount_position
            aim = (ox + spec.distance * math.cos(spec.bearing),
                   oy + spec.distance * math.sin(spec.bearing),
                   oz + spec.distance * math.tan(spec.elevation))
            self._route = (aim, tuple(spec.velocity), spec.stamp)

    @property
    def moving_unseen(self) -> bool:
        """Not yet seen, and the assignment says the target moves."""
        return self._last is None and self._route is not None and any(self._route[1])

    def predict(self, now: float, horizon: float = MAX_PREDICT) -> TargetQuery | None:
        """The query with the direction the target's motion gives for ``now``, and its age:
        before the first sighting, where the assignment's velocity takes its position (and the
        age since the decision); after it, where the apparent motion takes the last sighting,
        for at most ``horizon`` s past it."""
        q, last = self.query, self._last
        if q is None:
            return q
        if last is None:
            if self._route is None:
                return q
            (x, y, z), (vx, vy), stamp = self._route
            age = max(now - stamp, 0.0)
            dt = min(age, MAX_LEAD)
            point = (x + vx * dt, y + vy * dt, z)
            b, e = bearing_to_point(q.origin, point)
            return dataclasses.replace(q, bearing=b, elevation=e, age=age, routed=True,
                                       distance=math.hypot(point[0] - q.origin[0], point[1] - q.origin[1]))
        age = max(now - last.stamp, 0.0)
        dt = min(age, horizon)
        return dataclasses.replace(q, bearing=wrap(last.bearing + last.rate_b * dt),
                                   elevation=last.elevation + last.rate_e * dt, age=age)

    def find(self, detections: list[Detection], head: HeadState) -> Match | None:
        """The target in this frame (None: not found); a match becomes what is followed."""
        if self.query is None:
            self.match = None
            return None
        self.match = self.comparator.find(self.predict(head.stamp), self._candidates(detections, head),
                                          head.hfov)
        if self.match is not None:
            self._confirmed = None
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
        return self.comparator.find(self.predict(head.stamp), self._candidates(detections, head),
                                    head.hfov)

    def _candidates(self, detections: list[Detection], head: HeadState) -> list[Detection]:
        """``detections`` less the one the confirmed tracker (``start``) follows, if any."""
        if self._confirmed is None:        # none given, or this target already seen (find)
            return detections
        other = self._confirmed.peek(detections, head)
        return detections if other is None else [d for d in detections if d is not other.detection]

    def _observe(self, stamp: float, bearing: float, elevation: float) -> None:
        last = self._last
        new = _Sighting(stamp, bearing, elevation)
        if last is not None:
            gap = stamp - last.stamp
            new.gap = max(gap, 0.0)
            if gap < MIN_GAP:       # too close in time to tell motion from box jitter
                new.rate_b, new.rate_e = last.rate_b, last.rate_e
            else:
                a = SMOOTHING
                new.rate_b = a * wrap(bearing - last.bearing) / gap + (1 - a) * last.rate_b
                new.rate_e = a * (elevation - last.elevation) / gap + (1 - a) * last.rate_e
        self._last = new

    def lead(self, head: HeadState, horizon: float = MAX_PREDICT) -> TargetQuery | None:
        """The query predicted for when a slew from the head's pose to it would end (a few
        fixed-point steps of the head's top rates): where to send the head. ``horizon``: as in
        ``predict``."""
        t, q = 0.0, self.predict(head.stamp, horizon)
        if q is None or not q.has_position:
            return q
        for _ in range(LEAD_ITERATIONS):
            pan, tilt = head.aim(q.bearing, q.elevation)
            t = max(abs(wrap(pan - head.pan)) / head.max_pan_rate,
                    abs(tilt - head.tilt) / head.max_tilt_rate)
            q = self.predict(head.stamp + t, horizon)
        return q

    @property
    def moving_lost(self) -> bool:
        """Seen moving, and no longer followed (lost, ``widen``)."""
        last = self._last
        return (last is not None and self.query is not None and not self.query.tracking
                and (last.rate_b != 0.0 or last.rate_e != 0.0))

    @property
    def gap(self) -> float:
        """s between the latest sighting and the one before it (0 before two sightings): how
        long the target went unseen before it was found again."""
        return 0.0 if self._last is None else self._last.gap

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
