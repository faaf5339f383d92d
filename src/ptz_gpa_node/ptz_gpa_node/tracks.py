"""The Global Planner's tracker: detections of all cameras fused into global targets whose ids
stay stable across decisions (DESIGN.md section 6, "global targets").

Each track is a constant-velocity Kalman filter (``filterpy``) on the ground plane, state
(x, y, vx, vy), fed with the foot points of the detections associated to it (measurement noise
grows with range, as the foot point's error does). One ``update`` is one planner decision:

1. the input is checked whole (``input_check``); a bad one raises ``TrackerInputError`` and
   changes nothing;
2. the cameras' new frames are taken in stamp order; for each, every track is predicted to the
   frame's stamp and the frame's detections are assigned (``association``); matched tracks are
   updated at once (a lost track re-identified far from its prediction restarts its filter
   there), unmatched detections start tracks. Doing it frame by frame (rather than one
   assignment over all cameras) lets a second camera join the track the first camera's frame
   just started, and keeps a track to one detection per frame;
3. a frame already processed (same camera, same stamp: gpa_node hands the latest messages of
   each camera to every decision) is not fed to the filters again, which would count one
   measurement twice; its sightings are reported again on the tracks it went to;
4. LEA reports mark targets enhanced (DONE) and raise best confidences; tracks unseen for
   ``max_coast`` s are dropped; the rest are reported predicted to the decision's stamp.

Ids count up from 0 and are never reused until ``reset``. Nothing here reads a detection's
``truth_id``: the simulator's truth is for scoring only (``association_eval``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter
from ptz_common.detection import Detection

from .association import AssociationConfig, TrackCue, associate, measured_position
from .input_check import TrackerInputError, check_input
from .observation import LEA_DONE, GlobalTarget, PlannerInput, Sighting

__all__ = ['GlobalTracker', 'TrackerConfig', 'TrackerInputError']

_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class TrackerConfig:
    # Gates and cost weights of the detection-to-track association.
    association: AssociationConfig = field(default_factory=AssociationConfig)
    # m: 1-sigma foot-point error close to the camera (box jitter, a vehicle's near edge).
    measurement_sigma_floor: float = 0.7
    # m per m of range: the foot-point error's growth with range (grazing ray).
    measurement_sigma_per_metre: float = 0.008
    # m/s^2 per class: 1-sigma white-noise acceleration of the CV model. People stop and
    # turn at walking pace; vehicles turn at waypoints at up to 15 m/s, which a smaller value
    # follows a second or two late (tracks several metres off after each turn).
    accel_sigma: tuple[tuple[str, float], ...] = (('person', 1.5), ('vehicle', 5.0))
    # m/s^2 for a class not in accel_sigma.
    default_accel_sigma: float = 3.0
    # m/s: 1-sigma of the unknown velocity of a new track (between walking and driving).
    initial_speed_sigma: float = 5.0
    # s: a track not seen for longer than this is deleted: long enough to be remembered (and
    # re-identified by its look) while no camera looks at it (a scanning camera comes back
    # within ~20-40 s), short enough not to keep ghosts of targets that left for good.
    max_coast: float = 30.0
    # Frames with a sighting before a track is reported; 1 reports a target at its first frame
    # (the planner decides seconds apart and should not wait for a second look).
    confirm_hits: int = 1
    # s: a track with fewer than confirm_hits sightings is dropped after this long unseen.
    tentative_coast: float = 2.0
    # The fused feature is a running mean over this many sightings, then an exponential mean
    # of the same memory, so a target whose look changes (zoom, pose) is followed.
    feature_memory: int = 30

    def validate(self) -> None:
        self.association.validate()
        for cls, v in self.accel_sigma:
            if not (isinstance(cls, str) and math.isfinite(v) and v > 0):
                raise ValueError(f'tracker accel_sigma must be (class, m/s^2 > 0) pairs, got {(cls, v)!r}')
        for name in ('measurement_sigma_floor', 'default_accel_sigma', 'initial_speed_sigma', 'max_coast',
                     'tentative_coast'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'tracker {name} must be a finite number > 0, got {v!r}')
        if not (math.isfinite(self.measurement_sigma_per_metre) and self.measurement_sigma_per_metre >= 0):
            raise ValueError(f'tracker measurement_sigma_per_metre must be >= 0, '
                             f'got {self.measurement_sigma_per_metre!r}')
        if self.confirm_hits < 1 or self.feature_memory < 1:
            raise ValueError('tracker confirm_hits and feature_memory must be >= 1')

    def accel(self, class_name: str) -> float:
        return dict(self.accel_sigma).get(class_name, self.default_accel_sigma)


class _Track:
    """One global target's state between decisions (mutable, private to the tracker)."""

    def __init__(self, track_id: int, class_name: str, stamp: float, decision: int):
        self.id = track_id
        self.class_name = class_name
        self.kf: KalmanFilter | None = None     # None while the position is unknown
        self.t = stamp                          # s, time of the filter's state
        self.feature: np.ndarray | None = None  # running mean (not normalised)
        self.n_features = 0
        self.hits = 0
        self.born_decision = decision
        self.last_seen = stamp
        self.initial_confidence = 0.0
        self.best_confidence = 0.0
        self.enhanced = False
        self.bearings: dict[str, tuple[float, float]] = {}   # camera -> (bearing, stamp)
        self.sightings: dict[str, Sighting] = {}             # this decision's, per camera

    def fused_feature(self) -> np.ndarray | None:
        if self.feature is None:
            return None
        n = float(np.linalg.norm(self.feature))
        return self.feature / n if n > 1e-12 else None

    def position_sigma(self) -> float:
        return math.sqrt(0.5 * (self.kf.P[0, 0] + self.kf.P[1, 1])) if self.kf is not None else 0.0


class GlobalTracker:
    def __init__(self, cfg: TrackerConfig = TrackerConfig()):
        cfg.validate()
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        """A new episode: no tracks, ids from 0 again."""
        self._tracks: dict[int, _Track] = {}
        self._next_id = 0
        self._stamp: float | None = None
        self._decision = 0
        self._feature_dim: int | None = None
        self._frames: dict[str, float] = {}                         # camera -> processed stamp
        # camera -> (track id, sighting) of each detection of that frame, in detection order
        self._frame_tracks: dict[str, list[tuple[int, Sighting]]] = {}

    @property
    def stamp(self) -> float | None:
        """Stamp of the last accepted input (None after reset)."""
        return self._stamp

    def update(self, inp: PlannerInput) -> list[GlobalTarget]:
        """One planner decision: associate the cameras' new frames, return the reported
        targets (sorted by id) at ``inp.stamp``. Raises TrackerInputError (state unchanged)
        for an input that cannot be right."""
        self._feature_dim = check_input(inp, self._stamp, self._frames, self._feature_dim)
        self._stamp = inp.stamp
        self._decision += 1
        for tr in self._tracks.values():
            tr.sightings = {}
        order = {c.camera_id: k for k, c in enumerate(inp.cameras)}
        frames = [c for c in inp.cameras if c.detections]
        for cam in sorted(frames, key=lambda c: c.detections_stamp):
            if self._frames.get(cam.camera_id) == cam.detections_stamp:
                self._repeat_frame(cam.camera_id)
            else:
                self._process_frame(cam)
        for cam in inp.cameras:
            self._apply_lea(cam.lea)
        self._drop_stale(inp.stamp)
        return [self._report(tr, inp.stamp, order)
                for tr in sorted(self._tracks.values(), key=lambda t: t.id)
                if tr.hits >= self.cfg.confirm_hits]

    # ------------------------------------------------------------------ one frame

    def _process_frame(self, cam) -> None:
        ts, cid = cam.detections_stamp, cam.camera_id
        origin = (cam.head.mount_x, cam.head.mount_y)
        tracks = list(self._tracks.values())
        cues = [self._cue(tr, ts) for tr in tracks]
        dets = list(cam.detections)
        result = associate(self.cfg.association, dets, cid, origin, cues)
        went: list[tuple[int, Sighting] | None] = [None] * len(dets)   # per detection
        for i, j in result.matches:
            if i in result.reacquired and tracks[j].kf is not None:
                # Found again far from where its velocity took it (it turned or stopped while
                # unseen): the old state says nothing of where it goes now.
                tracks[j].kf = None
            went[i] = (tracks[j].id, self._observe(tracks[j], dets[i], cid, origin, ts))
        for i in result.unmatched:
            tr = _Track(self._next_id, dets[i].class_name, ts, self._decision)
            self._next_id += 1
            self._tracks[tr.id] = tr
            went[i] = (tr.id, self._observe(tr, dets[i], cid, origin, ts))
        self._frames[cid] = ts
        self._frame_tracks[cid] = went

    def _repeat_frame(self, cid: str) -> None:
        for track_id, sighting in self._frame_tracks.get(cid, ()):
            tr = self._tracks.get(track_id)
            if tr is not None:
                tr.sightings[cid] = sighting

    def _cue(self, tr: _Track, ts: float) -> TrackCue:
        """The track predicted to the frame at ``ts`` (the filter moves on: time only runs
        forward; a frame a few ms older than the track's state is taken at the state's time)."""
        if tr.kf is not None and ts > tr.t:
            dt = ts - tr.t
            F = np.eye(4)
            F[0, 2] = F[1, 3] = dt
            tr.kf.predict(F=F, Q=Q_discrete_white_noise(dim=2, dt=dt, var=self.cfg.accel(tr.class_name) ** 2,
                                                        block_size=2, order_by_dim=False))
            tr.t = ts
        position = (float(tr.kf.x[0]), float(tr.kf.x[1])) if tr.kf is not None else None
        bearings = {c: (b, ts - s) for c, (b, s) in tr.bearings.items()}
        speed = math.hypot(float(tr.kf.x[2]), float(tr.kf.x[3])) if tr.kf is not None else 0.0
        return TrackCue(class_name=tr.class_name, position=position,
                        position_sigma=tr.position_sigma(), speed=speed,
                        age=max(0.0, ts - tr.last_seen), feature=tr.fused_feature(),
                        bearings=bearings)

    def _observe(self, tr: _Track, det: Detection, cid: str, origin, ts: float) -> Sighting:
        cfg = self.cfg
        measured = measured_position(cfg.association, det, origin)
        if measured is not None:
            gx, gy = measured
            sigma = cfg.measurement_sigma_floor + cfg.measurement_sigma_per_metre * math.hypot(
                gx - origin[0], gy - origin[1])
            if tr.kf is None:
                tr.kf = self._new_filter(gx, gy, sigma)
                tr.t = max(tr.t, ts)
            else:
                tr.kf.update(np.array([gx, gy]), R=np.eye(2) * sigma ** 2, H=_H)
        if det.feature is not None:
            f = np.asarray(det.feature, dtype=np.float64).reshape(-1)
            f = f / float(np.linalg.norm(f))
            tr.n_features += 1
            if tr.feature is None:
                tr.feature = f.copy()
            else:
                tr.feature += (f - tr.feature) / min(tr.n_features, cfg.feature_memory)
        tr.hits += 1
        tr.last_seen = max(tr.last_seen, ts)
        tr.bearings[cid] = (float(det.bearing), ts)
        conf = float(det.confidence)
        if tr.born_decision == self._decision:
            tr.initial_confidence = max(tr.initial_confidence, conf)
        tr.best_confidence = max(tr.best_confidence, conf)
        s = Sighting(camera_id=cid, confidence=conf, bearing=float(det.bearing),
                     elevation=float(det.elevation), x_offset=float(det.x_offset),
                     y_offset=float(det.y_offset), area_ratio=float(det.area_ratio))
        tr.sightings[cid] = s
        return s

    def _new_filter(self, x: float, y: float, sigma: float) -> KalmanFilter:
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.x = np.array([x, y, 0.0, 0.0])
        kf.H = _H.copy()
        v = self.cfg.initial_speed_sigma
        kf.P = np.diag([sigma ** 2, sigma ** 2, v ** 2, v ** 2])
        kf.R = np.eye(2) * sigma ** 2
        return kf

    # ------------------------------------------------------------------ decision level

    def _apply_lea(self, lea) -> None:
        tr = self._tracks.get(lea.target_id)
        if tr is None:
            return
        if lea.state == LEA_DONE:
            tr.enhanced = True      # the success rule held once: it stays enhanced
        tr.best_confidence = max(tr.best_confidence, float(lea.best_confidence))

    def _drop_stale(self, stamp: float) -> None:
        cfg = self.cfg
        for tid in [t.id for t in self._tracks.values()
                    if stamp - t.last_seen > (cfg.max_coast if t.hits >= cfg.confirm_hits
                                              else cfg.tentative_coast)]:
            del self._tracks[tid]

    def _report(self, tr: _Track, stamp: float, order: dict[str, int]) -> GlobalTarget:
        position = velocity = (0.0, 0.0)
        if tr.kf is not None:
            x = tr.kf.x
            dt = max(0.0, stamp - tr.t)
            position = (float(x[0] + dt * x[2]), float(x[1] + dt * x[3]))
            velocity = (float(x[2]), float(x[3]))
        feature = tr.fused_feature()
        return GlobalTarget(
            id=tr.id, class_name=tr.class_name, position_known=tr.kf is not None,
            position=position, velocity=velocity,
            feature=None if feature is None else feature.copy(),
            sightings=tuple(tr.sightings[c] for c in sorted(tr.sightings, key=order.__getitem__)),
            initial_confidence=tr.initial_confidence, best_confidence=tr.best_confidence,
            enhanced=tr.enhanced, last_seen=tr.last_seen)
