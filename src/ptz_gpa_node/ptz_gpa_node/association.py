"""Which detection is which global target: the cost of a (detection, track) pair and the
assignment of one camera frame's detections to the planner's tracks.

The cost mixes two cues, each scaled to [0, 1] inside its gate:

- **ground position**: where the detection puts the target (its foot point
  ``Detection.ground``, moved ``centre_depth`` further along the line of sight: the box's
  bottom edge is the target's near edge, not its centre) against the track's predicted
  position, within a gate ``gate_floor + gate_per_metre * range`` plus the track's predicted
  uncertainty and a turn allowance. The foot point comes from a ray that grazes the ground: a
  one-pixel error of the box's bottom edge moves it along the ray by about
  range^2 / (height * focal length), so a fixed gate is either too tight far away or swallows
  neighbours close by.
- **appearance**: the cosine distance of L2-normalised features; below ``min_similarity``
  the pair is infeasible. A missing feature gives the neutral ``missing_appearance`` term.

A class mismatch is infeasible. A track lost for a while (``reid_after``) may be found again
beyond its gate, within the distance its class can travel in the time, by a strong look alone
(``reid_similarity``); the tracker then restarts its filter there.

Detections without a ground point (the ray through the box's bottom is above the horizon, or
the box is cut by the bottom border) cannot be placed on the ground; they join by **bearing
consistency + appearance**:

- against a track with a position: the angle between the detection's bearing and the bearing
  from the detection's camera to the track, within ``bearing_gate`` plus the angle the
  position gate subtends at that range, and (when both have features) a cosine of at least
  ``ray_min_similarity``, stricter than ``min_similarity`` because a ray alone does not say
  how far along it the target stands;
- against a *position-unknown* track (one born from such detections): the bearing it was last
  seen at from the same camera, widened by ``bearing_rate`` per second of coasting, and the
  same stricter appearance test; from a camera that never saw it only appearance can tell,
  so both features are then required.

A detection that joins nothing starts a new track (position-unknown when it has no ground
point; a later foot point of the same target gives it its position). Pairs are chosen per
camera frame with ``scipy.optimize.linear_sum_assignment`` over the cost matrix padded with one
"new track" column per detection (cost ``new_track_cost``), so a detection is only forced onto
a track when that is cheaper than starting one, and every track takes at most one detection of
the frame: two boxes of one image are two targets.

``match_matrix`` evaluates all pairs of a frame at once (numpy over detections x tracks, the
tracks as a ``TrackTable`` of arrays): at 64 cameras x 256 targets a decision has ~28k pairs,
and one Python call per pair was a third of the tracker's time. ``pair_match`` runs the same
code on one pair, so there is one rule, not two.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Mapping, Sequence

import numpy as np
from ptz_common.angles import wrap_array
from ptz_common.detection import Detection
from scipy.optimize import linear_sum_assignment

INFEASIBLE = math.inf


@dataclass(frozen=True)
class AssociationConfig:
    # m per class: how far behind the foot point (along the camera's line of sight) the
    # target's centre lies. The ray through the box's bottom edge meets the ground at the
    # target's nearest point; for a footprint of length L and width W seen from a random
    # direction the centre is on average (L + W) / pi further: 2.0 m for a 4.5 x 1.8 m car,
    # 0.3 m for a person. Classes not listed are taken at the foot point.
    centre_depth: tuple[tuple[str, float], ...] = (('person', 0.3), ('vehicle', 2.0))
    # m: the position gate never shrinks below this; covers what is left of a vehicle's
    # foot-point bias (its near corner depends on its heading) and box jitter close by.
    gate_floor: float = 3.0
    # m of gate per m of range from the detecting camera: foot-point error grows with range
    # (measured 95th percentile in the simulator: 1.5-4.6 % of the range).
    gate_per_metre: float = 0.05
    # Multiples of the track's predicted 1-sigma position error added to the gate: a track
    # that coasts (unseen, predicted by its velocity) is searched for in a wider area.
    gate_sigmas: float = 3.0
    # Fraction of the distance a track travelled since it was last seen (estimated speed x
    # time) added to the gate: the CV model does not know of turns, and a simulated vehicle
    # at 15 m/s turning 150 deg at a waypoint is 14 m off its prediction half a second later.
    turn_allowance: float = 1.5
    # m: the gate never exceeds this, however long a track coasted.
    max_gate: float = 30.0
    # Re-identification of a lost track beyond its gate: after reid_after s unseen, a
    # detection of its class within reach (max_speed x time unseen) whose feature has a
    # cosine >= reid_similarity with the track's may take it. In the simulator (40 scenarios,
    # scanning cameras) 0.04 % of different-target pairs of one scene pass 0.8, and 17 % of
    # the same target's pairs (other camera, range, haze) fall below it.
    reid_after: float = 1.0         # s
    reid_similarity: float = 0.8
    # m/s per class: the fastest a target of the class is assumed to move (reach of re-id).
    max_speed: tuple[tuple[str, float], ...] = (('person', 3.0), ('vehicle', 20.0))
    # Cosine similarity under which two features are never the same target. Looks overlap
    # (the same target seen from another camera falls below 0.41 in 1 % of pairs, different
    # targets pass 0.62 in 1 %), so this only rules out what is plainly different (0.1 % of
    # the same target's pairs are below 0.2); above it appearance weighs in the cost.
    min_similarity: float = 0.15
    # Stricter cosine for a detection without ground point (position along the ray unknown):
    # 0.2 % of different-target pairs pass 0.7.
    ray_min_similarity: float = 0.7
    # Share of the appearance term in the cost; the rest is the position (or bearing) term.
    appearance_weight: float = 0.5
    # Appearance term when a feature is missing: neutral, neither for nor against a pair.
    missing_appearance: float = 0.5
    # rad: bearing tolerance of a ground-less detection (box centre jitter, head readout).
    bearing_gate: float = 0.03
    # rad/s: how fast a position-unknown track's bearing may drift while it is not seen
    # (a person at 2 m/s crosses 0.02 rad/s at 100 m).
    bearing_rate: float = 0.03
    # Cost of leaving a detection unmatched (it starts a track); feasible pairs cost 0..1, so
    # any feasible pair is preferred to a birth unless it displaces a better one.
    new_track_cost: float = 1.0

    def validate(self) -> None:
        for name in _TABLES:
            for cls, v in getattr(self, name):
                if not (isinstance(cls, str) and math.isfinite(v) and v >= 0):
                    raise ValueError(f'association {name} must be (class, number >= 0) pairs, '
                                     f'got {(cls, v)!r}')
        for f in fields(self):
            if f.name in _TABLES:
                continue
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f'association {f.name} must be a finite number >= 0, got {v!r}')
        if self.gate_floor <= 0 or self.max_gate < self.gate_floor:
            raise ValueError(f'association gate_floor must be > 0 and <= max_gate '
                             f'(got {self.gate_floor}, {self.max_gate})')
        for name in ('min_similarity', 'ray_min_similarity', 'reid_similarity', 'appearance_weight',
                     'missing_appearance'):
            if getattr(self, name) > 1:
                raise ValueError(f'association {name} must be in [0, 1], got {getattr(self, name)}')
        if max(self.min_similarity, self.ray_min_similarity, self.reid_similarity) >= 1:
            raise ValueError('association min_similarity, ray_min_similarity and reid_similarity '
                             'must be < 1')

    def speed_limit(self, class_name: str) -> float:
        table = dict(self.max_speed)
        return table.get(class_name, max(table.values(), default=0.0))


_TABLES = ('centre_depth', 'max_speed')


@dataclass(frozen=True)
class TrackCue:
    """What association knows of one track at the time of a frame."""
    class_name: str
    position: tuple[float, float] | None = None  # m, predicted to the frame; None = unknown
    position_sigma: float = 0.0                  # m, 1-sigma of the predicted position
    speed: float = 0.0                           # m/s, estimated
    age: float = 0.0                             # s since it was last seen
    feature: np.ndarray | None = None            # L2-normalised fused appearance
    # Last world bearing (rad) from each camera that saw it, and how long ago (s): the only
    # geometry of a position-unknown track.
    bearings: Mapping[str, tuple[float, float]] = field(default_factory=dict)


def range_gate(cfg: AssociationConfig, range_m, position_sigma=0.0, travelled=0.0):
    """m: how far a foot point seen from ``range_m`` may lie from a track's prediction, for
    a track with a predicted 1-sigma error ``position_sigma`` that moved ``travelled`` m
    since it was last seen. Numbers give a float, arrays broadcast (``match_matrix``)."""
    gate = np.minimum(cfg.max_gate, cfg.gate_floor + cfg.gate_per_metre * range_m
                      + cfg.gate_sigmas * position_sigma + cfg.turn_allowance * travelled)
    return float(gate) if np.ndim(gate) == 0 else gate


def measured_position(cfg: AssociationConfig, det: Detection,
                      origin: tuple[float, float]) -> tuple[float, float] | None:
    """m: where ``det`` (seen from ``origin``) puts its target's centre on the ground: the
    foot point moved ``centre_depth`` further along the line of sight; None without a foot."""
    if det.ground is None:
        return None
    gx, gy = float(det.ground[0]), float(det.ground[1])
    depth = dict(cfg.centre_depth).get(det.class_name, 0.0)
    dx, dy = gx - origin[0], gy - origin[1]
    r = math.hypot(dx, dy)
    if depth == 0.0 or r < 1e-6:
        return gx, gy
    return gx + depth * dx / r, gy + depth * dy / r


@dataclass(frozen=True, eq=False)
class TrackTable:
    """The tracks of one camera frame as arrays, column j = track j: what ``match_matrix``
    reads (the tracker fills it from its state without a ``TrackCue`` per track)."""
    class_names: tuple[str, ...]     # the classes class_code indexes
    class_code: np.ndarray           # (m,) int
    known: np.ndarray                # (m,) bool: position known
    position: np.ndarray             # (m, 2) m, predicted to the frame; unused where not known
    position_sigma: np.ndarray       # (m,) m
    speed: np.ndarray                # (m,) m/s
    age: np.ndarray                  # (m,) s since last seen
    feature: np.ndarray | None       # (m, D) fused appearance, zero rows where missing; None: none
    feature_norm: np.ndarray         # (m,) norm of each feature row, 0 where missing
    # Last world bearing from this frame's camera and how long ago (s); NaN where that camera
    # never saw the track. Only read for position-unknown tracks.
    bearing: np.ndarray              # (m,) rad
    bearing_age: np.ndarray          # (m,) s

    def __len__(self) -> int:
        return len(self.class_code)

    @classmethod
    def from_cues(cls, cues: Sequence[TrackCue], camera_id: str) -> 'TrackTable':
        names = tuple(sorted({c.class_name for c in cues}))
        feats = [None if c.feature is None else np.asarray(c.feature, dtype=np.float64).reshape(-1)
                 for c in cues]
        dim = next((len(f) for f in feats if f is not None), None)
        seen = [c.bearings.get(camera_id, (math.nan, math.nan)) for c in cues]
        return cls(class_names=names,
                   class_code=np.array([names.index(c.class_name) for c in cues], dtype=np.int64),
                   known=np.array([c.position is not None for c in cues], dtype=bool),
                   position=np.array([c.position or (math.nan, math.nan) for c in cues],
                                     dtype=np.float64).reshape(-1, 2),
                   position_sigma=np.array([c.position_sigma for c in cues], dtype=np.float64),
                   speed=np.array([c.speed for c in cues], dtype=np.float64),
                   age=np.array([c.age for c in cues], dtype=np.float64),
                   feature=None if dim is None else np.array(
                       [np.zeros(dim) if f is None else f for f in feats]),
                   feature_norm=np.array([0.0 if f is None else float(np.linalg.norm(f))
                                          for f in feats]),
                   bearing=np.array([b for b, _ in seen], dtype=np.float64),
                   bearing_age=np.array([a for _, a in seen], dtype=np.float64))


def pair_cost(cfg: AssociationConfig, det: Detection, camera_id: str,
              origin: tuple[float, float], track: TrackCue) -> float:
    """Cost in [0, 1] of ``det`` (seen by ``camera_id`` mounted at ``origin`` x, y) being
    ``track``; INFEASIBLE outside the gates or for another class."""
    return pair_match(cfg, det, camera_id, origin, track)[0]


def pair_match(cfg: AssociationConfig, det: Detection, camera_id: str,
               origin: tuple[float, float], track: TrackCue) -> tuple[float, bool]:
    """(cost, reacquired): ``pair_cost`` and whether the pair lies beyond the track's
    position gate, a lost track found again by its look (its filter should restart there)."""
    cost, reacquired = match_matrix(cfg, [det], camera_id, origin, [track])
    return float(cost[0, 0]), bool(reacquired[0, 0])


def _similarities(detections: Sequence[Detection], tracks: TrackTable) -> np.ndarray:
    """(detections, tracks) cosine similarities, NaN where either feature is missing."""
    rows = [i for i, d in enumerate(detections) if d.feature is not None]
    if tracks.feature is None or not rows:
        return np.full((len(detections), len(tracks)), math.nan)
    feats = np.array([np.asarray(detections[i].feature, dtype=np.float64).reshape(-1) for i in rows])
    norms = np.array([float(np.linalg.norm(f)) for f in feats])
    # A norm under 1e-12 is a missing feature: NaN there (dividing by NaN does not warn).
    norms[norms < 1e-12] = math.nan
    track_norms = np.where(tracks.feature_norm < 1e-12, math.nan, tracks.feature_norm)
    s = (feats @ tracks.feature.T) / (norms[:, None] * track_norms)
    if len(rows) == len(detections):
        return s
    sim = np.full((len(detections), len(tracks)), math.nan)
    sim[rows] = s
    return sim


def match_matrix(cfg: AssociationConfig, detections: Sequence[Detection], camera_id: str,
                 origin: tuple[float, float],
                 tracks: TrackTable | Sequence[TrackCue]) -> tuple[np.ndarray, np.ndarray]:
    """(cost, reacquired), both (detections, tracks), of one camera frame: the cost in [0, 1]
    of each pair, INFEASIBLE outside the gates or for another class, and whether a pair lies
    beyond the track's position gate (a lost track found again by its look: its filter should
    restart there). All pairs at once, in three blocks (foot point x placed track, ray x placed
    track, any detection x position-unknown track); the arithmetic is the per-pair rule's, in
    its order, so the numbers are those of a loop over pairs."""
    if not isinstance(tracks, TrackTable):
        tracks = TrackTable.from_cues(tracks, camera_id)
    n, m = len(detections), len(tracks)
    no_pair = np.zeros((n, m), dtype=bool)
    if n == 0 or m == 0:
        return np.full((n, m), INFEASIBLE), no_pair
    codes = {c: k for k, c in enumerate(tracks.class_names)}
    same = np.array([codes.get(d.class_name, -1) for d in detections])[:, None] == tracks.class_code
    if not same.any():
        return np.full((n, m), INFEASIBLE), no_pair
    sim = _similarities(detections, tracks)
    has_sim = ~np.isnan(sim)
    measured = [measured_position(cfg, d, origin) for d in detections]
    grounded = np.array([p is not None for p in measured])
    known = tracks.known
    travelled = tracks.speed * tracks.age
    # geometric: the position or bearing term of a pair inside its gates (NaN: gated out);
    # threshold: the cosine the pair's look must reach (a ray's unless set here).
    ground = same & grounded[:, None] & known
    if ground.any():
        g = np.array([p if p is not None else (math.nan, math.nan) for p in measured])
        rng = np.array([math.hypot(p[0] - origin[0], p[1] - origin[1]) if p is not None
                        else math.nan for p in measured])
        gate = range_gate(cfg, rng[:, None], tracks.position_sigma, travelled)
        d = np.hypot(g[:, 0:1] - tracks.position[:, 0], g[:, 1:2] - tracks.position[:, 1])
        inside = ground & (d <= gate)
        limit = {c: cfg.speed_limit(c) for c in {det.class_name for det in detections}}
        reach = np.array([limit[det.class_name] for det in detections])[:, None] * tracks.age
        reacquired = ground & ~inside & (tracks.age >= cfg.reid_after) & has_sim & (d <= gate + reach)
        geometric = np.where(inside, d / gate, np.where(reacquired, 1.0, math.nan))
        threshold = np.where(inside, cfg.min_similarity,
                             np.where(reacquired, cfg.reid_similarity, cfg.ray_min_similarity))
    else:
        reacquired = no_pair
        geometric = np.full((n, m), math.nan)
        threshold = np.full((n, m), cfg.ray_min_similarity)
    bearing = np.array([float(det.bearing) for det in detections])
    rays = [i for i, p in enumerate(measured) if p is None]
    if rays and known.any():
        # A ray against a placed track: the bearing from this camera to the predicted track,
        # and the angle its position gate subtends there.
        dx, dy = tracks.position[:, 0] - origin[0], tracks.position[:, 1] - origin[1]
        r = np.maximum(np.hypot(dx, dy), 1e-6)
        gate = range_gate(cfg, r, tracks.position_sigma, travelled)
        off = np.abs(wrap_array(bearing[rays, None] - np.arctan2(dy, dx)))
        allowed = cfg.bearing_gate + np.arctan2(gate, r)
        within = same[rays] & known & (off <= allowed)
        geometric[rays] = np.where(within, off / allowed, geometric[rays])
    unplaced = np.flatnonzero(~known)
    if unplaced.size and same[:, unplaced].any():
        # A position-unknown track: the bearing it was last seen at from this camera, widened
        # by the time since; never seen from here, appearance alone decides, so it must be
        # there on both sides.
        b, age = tracks.bearing[unplaced], tracks.bearing_age[unplaced]
        seen = ~np.isnan(b)
        off = np.where(seen, np.abs(wrap_array(bearing[:, None] - b)), 1.0)
        allowed = np.where(seen, cfg.bearing_gate + cfg.bearing_rate * np.maximum(age, 0.0), 1.0)
        within = same[:, unplaced] & (seen | has_sim[:, unplaced]) & (off <= allowed)
        geometric[:, unplaced] = np.where(within, off / allowed, geometric[:, unplaced])
    app = np.where(has_sim, (1.0 - sim) / (1.0 - threshold), cfg.missing_appearance)
    ok = ~np.isnan(geometric) & (~has_sim | (sim >= threshold))
    w = cfg.appearance_weight
    return np.where(ok, (1.0 - w) * geometric + w * app, INFEASIBLE), reacquired & ok


def cost_matrix(cfg: AssociationConfig, detections: Sequence[Detection], camera_id: str,
                origin: tuple[float, float], tracks: TrackTable | Sequence[TrackCue]) -> np.ndarray:
    """(detections, tracks) costs of one camera frame; INFEASIBLE where a pair is gated out."""
    return match_matrix(cfg, detections, camera_id, origin, tracks)[0]


@dataclass(frozen=True)
class Assignment:
    matches: tuple[tuple[int, int], ...]   # (detection index, track index)
    unmatched: tuple[int, ...]             # detection indices that start tracks
    reacquired: frozenset[int] = frozenset()   # matched detections that re-identify a lost track


def assign(cost: np.ndarray, new_track_cost: float) -> Assignment:
    """The cheapest one-to-one choice for one frame: each detection takes one track or starts
    one, each track takes at most one detection."""
    n, m = cost.shape
    if n == 0:
        return Assignment((), ())
    # One private "new track" column per detection: a birth costs new_track_cost, so the
    # solver weighs a mediocre pair against leaving the detection to start a track.
    birth = np.full((n, n), INFEASIBLE)
    np.fill_diagonal(birth, new_track_cost)
    rows, cols = linear_sum_assignment(np.hstack([cost, birth]))
    matches = tuple((int(i), int(j)) for i, j in zip(rows, cols) if j < m)
    matched = {i for i, _ in matches}
    return Assignment(matches, tuple(i for i in range(n) if i not in matched))


def associate(cfg: AssociationConfig, detections: Sequence[Detection], camera_id: str,
              origin: tuple[float, float],
              tracks: TrackTable | Sequence[TrackCue]) -> Assignment:
    """Cost and assignment of one camera frame in one call, re-identifications marked."""
    cost, reacquired = match_matrix(cfg, detections, camera_id, origin, tracks)
    a = assign(cost, cfg.new_track_cost)
    return Assignment(a.matches, a.unmatched,
                      frozenset(i for i, j in a.matches if reacquired[i, j]))
