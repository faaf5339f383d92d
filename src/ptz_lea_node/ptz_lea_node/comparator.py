"""The feature comparator: which detection in view is the assigned target?

It scores every detection by appearance (cosine similarity of features, the paper's comparator)
and by position (angle between the detection's world ray and where the target is expected:
the assignment's bearing/elevation at first, then wherever the LEA last saw it), and, while
acquiring, by range (the detection's foot point against the assignment's distance). Once found,
the LEA follows the target with its own latest feature and direction. World angles do
not change when the head pans or zooms, so the same score tracks the target through the LEA's
own moves. Either cue may be missing (no feature from a GPA that has none; no bearing in
standalone mode); the score then rests on the other.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ptz_common.angles import angle_between
from ptz_common.detection import NO_ID, Detection

from .features import similarity


@dataclass(frozen=True)
class ComparatorConfig:
    appearance_weight: float = 0.6   # share of the appearance term when both cues exist
    position_sigma: float = 0.02     # rad: angular error at which the position term is e^-1/2
    position_gate: float = 0.06      # rad: from an assignment's bearing, further is never the target
    track_gate: float = 0.02         # rad: from where it was last seen (the LEA follows it) ...
    track_gate_fov: float = 0.05     # ... plus this fraction of the current hfov (moving targets)
    range_gate: float = 0.4          # |ln(range / assigned distance)| above this is not the target
    range_sigma: float = 0.15        # ln-range error at which the range term is e^-1/2
    min_appearance: float = 0.35     # cosine to the assignment's feature below this rejects
    track_min_appearance: float = 0.5   # cosine to the LEA's own last view below this rejects
    strong_appearance: float = 0.8   # cosine from which appearance alone may widen the gate ...
    appearance_gate: float = 0.2     # ... to this many rad around the assignment's bearing
    track_bonus: float = 0.15        # added for the same track id as last time (continuity)
    class_must_match: bool = True    # a vehicle is never taken for a person
    gate_growth: float = 0.05        # rad per s since the target was last seen: how far it may
                                     # have strayed from where its motion predicts it
    max_age: float = 6.0             # s: the gates stop growing (a stale guess is only a guess)
    route_gate_growth: float = 0.015  # rad per s since the decision, before the first sighting:
                                     # the planner's position moved on with its track velocity, so
                                     # the guess drifts by that velocity's error only

    def validate(self) -> None:
        if not 0.0 <= self.appearance_weight <= 1.0:
            raise ValueError(f'appearance_weight must be in [0, 1], got {self.appearance_weight}')
        if min(self.position_sigma, self.position_gate, self.track_gate) <= 0:
            raise ValueError('position_sigma, position_gate and track_gate must be > 0')
        if min(self.gate_growth, self.route_gate_growth, self.max_age) < 0:
            raise ValueError('gate_growth, route_gate_growth and max_age must be >= 0')


@dataclass(frozen=True)
class TargetQuery:
    """What is known of the target being looked for."""
    feature: np.ndarray | None = None   # L2-normalised appearance, None/empty if unknown
    bearing: float = math.nan           # rad, world direction from this camera's mount
    elevation: float = math.nan
    class_name: str = ''                # '' = any
    track_id: int = NO_ID               # local track it was last matched to
    tracking: bool = False              # bearing is where it was last seen, not the assignment's
    distance: float = math.nan          # m, from the mount (assignment), nan if unknown
    origin: tuple[float, float, float] | None = None   # m, the mount, to range ground points
    age: float = 0.0                    # s since bearing/distance were measured (0: just now)
    routed: bool = False                # bearing/distance moved on with the planner's velocity

    @property
    def has_feature(self) -> bool:
        return self.feature is not None and np.asarray(self.feature).size > 0

    @property
    def has_position(self) -> bool:
        return math.isfinite(self.bearing) and math.isfinite(self.elevation)


@dataclass(frozen=True)
class Match:
    detection: Detection
    score: float
    appearance: float        # cosine similarity (nan when not used)
    angle: float             # rad from the expected direction (nan when not used)


class FeatureComparator:
    def __init__(self, cfg: ComparatorConfig = ComparatorConfig()):
        cfg.validate()
        self.cfg = cfg

    def score(self, query: TargetQuery, det: Detection, hfov: float = 0.0) -> Match | None:
        """``hfov``: the current field of view, which scales the tracking gate (a target that
        moves shifts by more of the picture at tele)."""
        c = self.cfg
        if c.class_must_match and query.class_name and det.class_name != query.class_name:
            return None
        use_app = query.has_feature and det.feature is not None and np.asarray(det.feature).size > 0
        use_pos = query.has_position and math.isfinite(det.bearing) and math.isfinite(det.elevation)
        app = similarity(query.feature, det.feature) if use_app else math.nan
        ang = angle_between(query.bearing, query.elevation, det.bearing, det.elevation) \
            if use_pos else math.nan
        # The GPA's feature may come from a distant neighbour's few pixels; once the LEA follows
        # the target it compares with its own last view, which must match more closely.
        if use_app and app < (c.track_min_appearance if query.tracking else c.min_appearance):
            return None
        if query.tracking:
            gate = c.track_gate + c.track_gate_fov * hfov
        elif use_app and app >= c.strong_appearance:
            # A clear appearance match outweighs a GPA bearing that is a few degrees off.
            gate = max(c.position_gate, c.appearance_gate)
        else:
            gate = c.position_gate
        age = min(max(query.age, 0.0), c.max_age)
        gate += (c.route_gate_growth if query.routed else c.gate_growth) * age
        if use_pos and ang > gate:
            return None
        pos_term = math.exp(-0.5 * (ang / c.position_sigma) ** 2) if use_pos else math.nan
        # Range from the foot point tells apart targets on one bearing at different distances;
        # it only helps to acquire (while tracking, the last seen direction is better).
        if (not query.tracking and math.isfinite(query.distance) and query.origin is not None
                and det.ground is not None):
            rng = math.dist(det.ground[:2], query.origin[:2])
            err = abs(math.log(max(rng, 1e-3) / max(query.distance, 1e-3)))
            if err > c.range_gate:
                return None
            if use_pos:
                pos_term *= math.exp(-0.5 * (err / c.range_sigma) ** 2)
        if use_app and use_pos:
            s = c.appearance_weight * app + (1 - c.appearance_weight) * pos_term
        elif use_app:
            s = app
        elif use_pos:
            s = pos_term
        else:
            s = 0.5  # nothing to tell candidates apart: any detection of the right class
        if query.track_id != NO_ID and det.track_id == query.track_id:
            s += c.track_bonus
        return Match(detection=det, score=s, appearance=app, angle=ang)

    def find(self, query: TargetQuery, detections: list[Detection],
             hfov: float = 0.0) -> Match | None:
        """The best-scoring detection that passes the gates (class, appearance, angle, range),
        or None when the target is not in view."""
        best = None
        for det in detections:
            m = self.score(query, det, hfov)
            if m is not None and (best is None or m.score > best.score):
                best = m
        return best
