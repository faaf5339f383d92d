"""The Global Planner's tracker: detections of all cameras fused into global targets whose ids
stay stable across decisions (DESIGN.md section 6, "global targets").

Each track is a constant-velocity Kalman filter on the ground plane, state (x, y, vx, vy), fed
with the foot points of the detections associated to it (measurement noise grows with range, as
the foot point's error does). The filters are filterpy's ``KalmanFilter`` equations evaluated
for all tracks at once (``cv_predict``, ``cv_update``) on arrays that hold every track's
numbers (``_States``), and association costs a whole frame in one call: at 64 cameras x 256
targets a decision is ~50 frames x ~250 tracks, which per-track filterpy predicts and per-pair
costs made ~450 ms. One ``update`` is one planner decision:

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
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from ptz_common.detection import Detection

from .association import AssociationConfig, TrackTable, associate, measured_position
from .input_check import TrackerInputError, check_input
from .observation import LEA_DONE, GlobalTarget, PlannerInput, Sighting

__all__ = ['GlobalTracker', 'TrackerConfig', 'TrackerInputError']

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


def cv_predict(x: np.ndarray, P: np.ndarray, dt: np.ndarray, var: np.ndarray) -> None:
    """``KalmanFilter.predict`` of filterpy for k constant-velocity filters at once, in place:
    states (x, y, vx, vy) ``x`` (4, k), covariances ``P`` (4, 4, k) (the filter index last,
    so each entry is one contiguous vector), F = [[I, dt I], [0, I]] and
    Q = Q_discrete_white_noise(dim=2, dt, var, block_size=2, order_by_dim=False). F is
    written out (it adds dt times the velocity rows, then columns) and Q's entries are
    filterpy's expressions, so the numbers are filterpy's up to the last bits of its BLAS
    products. dt = 0 leaves a filter exactly as it was."""
    x[:2] += dt * x[2:]
    P[:2] += dt * P[2:]
    P[:, :2] += dt * P[:, 2:]
    q_pp, q_pv, q_vv = 0.25 * dt ** 4 * var, 0.5 * dt ** 3 * var, dt ** 2 * var
    for a in (0, 1):
        P[a, a] += q_pp
        P[a, a + 2] += q_pv
        P[a + 2, a] += q_pv
        P[a + 2, a + 2] += q_vv


def cv_update(x: np.ndarray, P: np.ndarray, z: np.ndarray, r: np.ndarray):
    """``KalmanFilter.update`` of filterpy (Joseph form, P = A P A' + K R K' with A = I - K H)
    for k filters at once, same layout as ``cv_predict``: positions ``z`` (2, k) measured with
    H = [I 0] and R = r I (``r`` (k,), m^2). H picks the position, so the products are
    written out on the gain's two columns K0, K1. Returns the new (x, P)."""
    s00, s01, s10, s11 = P[0, 0] + r, P[0, 1], P[1, 0], P[1, 1] + r     # S = H P H' + R
    det = s00 * s11 - s01 * s10
    K0 = P[:, 0] * (s11 / det) + P[:, 1] * (-s10 / det)                  # K = P H' S^-1
    K1 = P[:, 0] * (-s01 / det) + P[:, 1] * (s00 / det)
    x = x + (K0 * (z[0] - x[0]) + K1 * (z[1] - x[1]))
    AP = P - K0[:, None] * P[0][None] - K1[:, None] * P[1][None]
    APA = AP - AP[:, 0][:, None] * K0[None] - AP[:, 1][:, None] * K1[None]
    return x, APA + (K0 * r)[:, None] * K0[None] + (K1 * r)[:, None] * K1[None]


class _States:
    """The numbers of all tracks as arrays, track k = the k-th live track in id order (the
    order association sees them in, so k is a column of the frame's cost matrix): the CV
    filter (x, P, the time t of its state, whether it exists), when the track was last seen,
    its class code and acceleration variance, its feature's running mean (not normalised) and
    the fused feature (normalised, with its norm; 0 = none). The filter's arrays have the
    track index last (``cv_predict``), the features first (rows of a matrix product). At 64
    cameras x 256 targets a decision has ~50 frames x ~250 tracks; one filterpy predict per
    track and frame took most of its time."""

    _LAST = {'x': (4,), 'P': (4, 4)}           # shape before the track axis
    _FIRST = {'known': (), 't': (), 'last_seen': (), 'var': (), 'code': (), 'fused_norm': ()}
    _TYPES = {'known': bool, 'code': np.int64}

    def __init__(self):
        self.n = 0          # tracks in use
        self.dim = 0        # feature length, 0 until a feature is seen
        self._allocate(64)

    def _shapes(self) -> dict:
        return {**self._FIRST, 'feature': (self.dim,), 'fused': (self.dim,)}

    def _allocate(self, cap: int) -> None:
        n = self.n
        for name, shape in self._LAST.items():
            new, old = np.zeros((*shape, cap)), getattr(self, name, None)
            if old is not None:
                new[..., :n] = old[..., :n]
            setattr(self, name, new)
        for name, shape in self._shapes().items():
            new = np.zeros((cap, *shape), dtype=self._TYPES.get(name, np.float64))
            old = getattr(self, name, None)
            if old is not None and old.shape[1:] == shape:
                new[:n] = old[:n]
            setattr(self, name, new)

    def set_dim(self, dim: int) -> None:
        """The episode's feature length, once known (every track so far has no feature)."""
        self.dim = dim
        self._allocate(len(self.t))

    def add(self, code: int, var: float, stamp: float) -> int:
        if self.n == len(self.t):
            self._allocate(2 * self.n)
        k, self.n = self.n, self.n + 1
        self.x[..., k] = self.P[..., k] = 0.0
        for name in ('known', 'feature', 'fused', 'fused_norm'):
            getattr(self, name)[k] = 0
        self.t[k] = self.last_seen[k] = stamp
        self.var[k], self.code[k] = var, code
        return k

    def keep(self, tracks: np.ndarray) -> None:
        """Keep only ``tracks`` (ascending indices), packed to the front in that order."""
        k = len(tracks)
        for name in self._LAST:
            a = getattr(self, name)
            a[..., :k] = a[..., tracks]
        for name in self._shapes():
            a = getattr(self, name)
            a[:k] = a[tracks]
        self.n = k


_FilterState = namedtuple('_FilterState', 'x P')


class _Track:
    """One global target's bookkeeping between decisions (mutable, private to the tracker);
    its numbers are entry ``slot`` of the tracker's ``_States``."""

    def __init__(self, track_id: int, class_name: str, decision: int, states: _States, slot: int):
        self.id = track_id
        self.class_name = class_name
        self.slot = slot
        self._states = states
        self.n_features = 0
        self.hits = 0
        self.born_decision = decision
        self.initial_confidence = 0.0
        self.best_confidence = 0.0
        self.enhanced = False
        self.bearings: dict[str, tuple[float, float]] = {}   # camera -> (bearing, stamp)
        self.sightings: dict[str, Sighting] = {}             # this decision's, per camera

    @property
    def kf(self) -> _FilterState | None:
        """The filter's state under filterpy's names (copies of x and P), for inspection;
        None while the position is unknown."""
        st, k = self._states, self.slot
        return _FilterState(st.x[:, k].copy(), st.P[:, :, k].copy()) if st.known[k] else None


class GlobalTracker:
    def __init__(self, cfg: TrackerConfig = TrackerConfig()):
        cfg.validate()
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        """A new episode: no tracks, ids from 0 again."""
        self._tracks: dict[int, _Track] = {}       # id order = slot order of _states
        self._states = _States()
        self._classes: dict[str, int] = {}          # class name -> code in _states
        self._next_id = 0
        self._stamp: float | None = None
        self._decision = 0
        self._feature_dim: int | None = None
        self._frames: dict[str, float] = {}                         # camera -> processed stamp
        # camera -> (track id, sighting) of each detection of that frame, in detection order
        self._frame_tracks: dict[str, list[tuple[int, Sighting]]] = {}

    def forget(self) -> None:
        """The scene was cleared (a simulator reset, an operator starting over): every track is
        dropped, as ``reset`` does, but ids go on counting, so no earlier id (an LEA may still
        report one) names a new target, and stamps must still not go back."""
        next_id, stamp, decision, dim = self._next_id, self._stamp, self._decision, self._feature_dim
        self.reset()
        self._next_id, self._stamp, self._decision, self._feature_dim = next_id, stamp, decision, dim

    @property
    def stamp(self) -> float | None:
        """Stamp of the last accepted input (None after reset)."""
        return self._stamp

    def track_ids(self) -> list[int]:
        """Ids of the tracks held now, reported or not yet (sorted)."""
        return sorted(self._tracks)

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
        return [self._report(tr, inp.stamp, order) for tr in self._tracks.values()
                if tr.hits >= self.cfg.confirm_hits]

    # ------------------------------------------------------------------ one frame

    def _process_frame(self, cam) -> None:
        ts, cid = cam.detections_stamp, cam.camera_id
        origin = (cam.head.mount_x, cam.head.mount_y)
        tracks = list(self._tracks.values())
        self._predict(ts)
        dets = list(cam.detections)
        result = associate(self.cfg.association, dets, cid, origin, self._table(tracks, cid, ts))
        went: list[tuple[int, Sighting] | None] = [None] * len(dets)   # per detection
        measured: list[tuple[int, float, float, float]] = []           # filter updates due
        for i, j in result.matches:
            if i in result.reacquired:
                # Found again far from where its velocity took it (it turned or stopped while
                # unseen): the old state says nothing of where it goes now.
                self._states.known[tracks[j].slot] = False
            went[i] = (tracks[j].id, self._observe(tracks[j], dets[i], cid, origin, ts, measured))
        for i in result.unmatched:
            cls = dets[i].class_name
            code = self._classes.setdefault(cls, len(self._classes))
            tr = _Track(self._next_id, cls, self._decision, self._states,
                        self._states.add(code, self.cfg.accel(cls) ** 2, ts))
            self._next_id += 1
            self._tracks[tr.id] = tr
            went[i] = (tr.id, self._observe(tr, dets[i], cid, origin, ts, measured))
        if measured:
            # One batch: a track takes at most one detection per frame, so the updates are
            # independent of each other and of the rest of the frame.
            st = self._states
            ks = np.array([m[0] for m in measured])
            st.x[:, ks], st.P[:, :, ks] = cv_update(st.x[:, ks], st.P[:, :, ks],
                                                    np.array([m[1:3] for m in measured]).T,
                                                    np.array([m[3] for m in measured]))
        self._frames[cid] = ts
        self._frame_tracks[cid] = went

    def _repeat_frame(self, cid: str) -> None:
        for track_id, sighting in self._frame_tracks.get(cid, ()):
            tr = self._tracks.get(track_id)
            if tr is not None:
                tr.sightings[cid] = sighting

    def _predict(self, ts: float) -> None:
        """Every filter moved on to the frame at ``ts`` (time only runs forward: a frame a few
        ms older than a filter's state is taken at the state's time). Each frame's stamp is a
        step even for a track this frame cannot see: the discrete noise of two steps is not
        that of one step over both, so skipping one would change the numbers."""
        st, n = self._states, self._states.n
        due = st.known[:n] & (st.t[:n] < ts)
        if due.any():
            # All tracks at once, dt = 0 for the rest (cheaper than gathering the due ones).
            cv_predict(st.x[:, :n], st.P[:, :, :n], np.where(due, ts - st.t[:n], 0.0), st.var[:n])
            st.t[:n][due] = ts

    def _table(self, tracks: list[_Track], cid: str, ts: float) -> TrackTable:
        """What association knows of every track at the frame ``ts`` of camera ``cid``."""
        st, n = self._states, self._states.n
        known = st.known[:n]
        x, P = st.x[:, :n], st.P[:, :, :n]
        bearing, bearing_age = np.full(n, math.nan), np.full(n, math.nan)
        for k in np.flatnonzero(~known):            # only a position-unknown track's is read
            seen = tracks[k].bearings.get(cid)
            if seen is not None:
                bearing[k], bearing_age[k] = seen[0], ts - seen[1]
        return TrackTable(
            class_names=tuple(self._classes), class_code=st.code[:n], known=known,
            position=x[:2].T,
            position_sigma=np.where(known, np.sqrt(0.5 * (P[0, 0] + P[1, 1])), 0.0),
            speed=np.where(known, np.hypot(x[2], x[3]), 0.0),
            age=np.maximum(0.0, ts - st.last_seen[:n]),
            feature=st.fused[:n] if st.dim else None, feature_norm=st.fused_norm[:n],
            bearing=bearing, bearing_age=bearing_age)

    def _observe(self, tr: _Track, det: Detection, cid: str, origin, ts: float,
                 measured: list) -> Sighting:
        cfg, st, k = self.cfg, self._states, tr.slot
        ground = measured_position(cfg.association, det, origin)
        if ground is not None:
            gx, gy = ground
            sigma = cfg.measurement_sigma_floor + cfg.measurement_sigma_per_metre * math.hypot(
                gx - origin[0], gy - origin[1])
            if not st.known[k]:
                v = cfg.initial_speed_sigma
                st.x[:, k] = (gx, gy, 0.0, 0.0)
                st.P[:, :, k] = np.diag([sigma ** 2, sigma ** 2, v ** 2, v ** 2])
                st.known[k] = True
                st.t[k] = max(st.t[k], ts)
            else:
                measured.append((k, gx, gy, sigma ** 2))
        if det.feature is not None:
            f = np.asarray(det.feature, dtype=np.float64).reshape(-1)
            f = f / float(np.linalg.norm(f))
            if not st.dim:
                st.set_dim(len(f))
            tr.n_features += 1
            mean = st.feature[k]
            if tr.n_features == 1:
                mean[:] = f
            else:
                mean += (f - mean) / min(tr.n_features, cfg.feature_memory)
            n = float(np.linalg.norm(mean))
            st.fused[k] = mean / n if n > 1e-12 else 0.0
            st.fused_norm[k] = float(np.linalg.norm(st.fused[k])) if n > 1e-12 else 0.0
        tr.hits += 1
        st.last_seen[k] = max(st.last_seen[k], ts)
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

    # ------------------------------------------------------------------ decision level

    def _apply_lea(self, lea) -> None:
        tr = self._tracks.get(lea.target_id)
        if tr is None:
            return
        if lea.state == LEA_DONE:
            tr.enhanced = True      # the success rule held once: it stays enhanced
        tr.best_confidence = max(tr.best_confidence, float(lea.best_confidence))

    def _drop_stale(self, stamp: float) -> None:
        cfg, st = self.cfg, self._states
        stale = [tr.id for tr in self._tracks.values()
                 if stamp - st.last_seen[tr.slot] > (cfg.max_coast if tr.hits >= cfg.confirm_hits
                                                    else cfg.tentative_coast)]
        if not stale:
            return
        for tid in stale:
            del self._tracks[tid]
        st.keep(np.array([tr.slot for tr in self._tracks.values()], dtype=np.int64))
        for k, tr in enumerate(self._tracks.values()):
            tr.slot = k

    def _report(self, tr: _Track, stamp: float, order: dict[str, int]) -> GlobalTarget:
        st, k = self._states, tr.slot
        position = velocity = (0.0, 0.0)
        if st.known[k]:
            x = st.x[:, k]
            dt = max(0.0, stamp - float(st.t[k]))
            position = (float(x[0] + dt * x[2]), float(x[1] + dt * x[3]))
            velocity = (float(x[2]), float(x[3]))
        return GlobalTarget(
            id=tr.id, class_name=tr.class_name, position_known=bool(st.known[k]),
            position=position, velocity=velocity,
            feature=st.fused[k].copy() if st.fused_norm[k] > 0 else None,
            sightings=tuple(tr.sightings[c] for c in sorted(tr.sightings, key=order.__getitem__)),
            initial_confidence=tr.initial_confidence, best_confidence=tr.best_confidence,
            enhanced=tr.enhanced, last_seen=float(st.last_seen[k]))
