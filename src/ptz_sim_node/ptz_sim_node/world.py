"""One simulated world: PTZ heads on poles, targets, occluders, and what a detector would report.

``World`` is what sim_node, the single- and multi-camera envs and every test drive. It holds the
heads and targets as small numpy arrays (cameras x axes, targets) and evaluates all
camera-target pairs at once through :func:`view.compute_view`, the same code BatchSim runs over
many worlds.

**One frame clock.** Camera c takes frame k at ``k / frame_rate_c`` s after reset (a scenario
field, default 10 Hz), and the world takes every frame at its instant inside any
``advance(dt)``: heads and targets are moved to that instant, the view is computed at that pose
(with the blur of the head's speed then), and the frame gets its own noise. How often, or in
what steps, the world is advanced changes nothing: a 2 s ``advance`` takes the same 20 frames
as 2000 steps of 1 ms. Detections and observed scores are those of each camera's latest frame;
``view()`` (truth, metrics) is the continuous state now.

**Common random numbers.** Frame noise is AR(1) in time per camera-target pair (correlation
time ``ConfidenceParams.noise_correlation_time``) over draws that are a function of (world
seed, camera, target, frame) alone (``crn``): two methods that look at one target from one pose
at one frame see the same noise, whatever they did before.

The world applies the workspace's one success rule (``ptz_common.success.SuccessRule``) to every
frame: a streak per camera-target pair of frames whose *observed* score (0 when missed or out
of view) reached the threshold; a target is enhanced once some camera's streak is confirmed.
The same rule on the noise-free expected score gives the noise-free variant, reported beside
it (``enhanced_noise_free``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptz_common.angles import bearing_to_point, wrap
from ptz_common.camera_model import pixel_rays, project_points
from ptz_common.command import MODE_STOP, CommandError, HeadCommand
from ptz_common.detection import Detection
from ptz_common.head import STATUS_OK, HeadState
from ptz_common.kinematics import (AXIS_IDLE, AXIS_VELOCITY, HeadArrays, advance as advance_heads,
                                   apply_command)
from ptz_common.optics import tan_half_hfov_loglinear
from ptz_common.success import DEFAULT_RULE, SuccessRule

from . import confidence as conf_model
from . import crn
from .geometry import CameraArrays, TargetArrays
from .occlusion import OccluderArrays, OcclusionCache
from .scenario import Scenario
from .motion import PathArrays, PathState, initial_velocity, move_paths, move_straight
from .view import View, compute_view, pair_geometry

__all__ = ['World', 'SimDetection', 'TruthTarget', 'Truth', 'Metrics']

MAX_SUBSTEP = 0.5   # s; target bounces are resolved at this granularity inside one advance()
FRAME_TOLERANCE = 1e-9   # s: a frame instant this close to the end of an advance() is inside it
STATUS_MESSAGE = 'simulated'   # PtzState.status_message of every simulated head


@dataclass(frozen=True)
class SimDetection:
    """One modelled detection in one camera image (pixels of the camera's ``image_size``)."""
    truth_id: int
    class_name: str
    confidence: float           # noisy detector score
    cx: float                   # px, box centre
    cy: float
    width: float                # px
    height: float
    truncated: bool             # box cut by the image border
    image_width: int
    image_height: int
    x_offset: float             # (cx - W/2) / W
    y_offset: float             # (cy - H/2) / H
    area_ratio: float           # width * height / (W * H)
    expected_confidence: float  # noise-free score of this frame
    occluded: float             # fraction of the target hidden

    def to_detection(self, image_size: tuple[int, int] | None = None) -> Detection:
        """The workspace's Detection of this box: same class, score, truncation and truth id,
        and the same pixels, or the box scaled to another ``image_size`` (width, height) of the
        same camera view (a published image rendered at another size). No rays: those need the
        head state (``ptz_common.detection.annotate_rays``); the noise-free fields stay here."""
        w, h = self.image_width, self.image_height
        sx = sy = 1.0
        if image_size is not None and tuple(image_size) != (w, h):
            sx, sy = image_size[0] / w, image_size[1] / h
            w, h = int(image_size[0]), int(image_size[1])
        return Detection(class_name=self.class_name, confidence=self.confidence,
                         cx=self.cx * sx, cy=self.cy * sy, width=self.width * sx,
                         height=self.height * sy, image_width=w, image_height=h,
                         truncated=self.truncated, truth_id=self.truth_id)


@dataclass(frozen=True)
class TruthTarget:
    id: int
    class_name: str
    position: tuple[float, float]     # m, world frame
    heading: float                    # rad
    speed: float                      # m/s
    size: tuple[float, float, float]  # m, length, width, height
    difficulty: float
    visible_in: tuple[str, ...]       # cameras that can detect it now (in view, score >= threshold)
    confidence: tuple[float, ...]     # expected confidence per camera
    best_confidence: float            # best expected confidence any camera reached since reset
    enhanced: bool                    # the success rule held on observed scores of one camera
    enhanced_noise_free: bool = False  # the same rule on the noise-free expected scores


@dataclass(frozen=True)
class Truth:
    step: int
    time: float
    scenario: str
    camera_ids: tuple[str, ...]
    targets: tuple[TruthTarget, ...]


@dataclass(frozen=True)
class Metrics:
    """Live ACR/VERA since the last reset (paper section 4.3). ``acr`` is the coverage averaged
    over every frame instant since reset (``ACR_time``), the same for every caller."""
    step: int
    num_targets: int
    num_covered: int
    num_enhanced: int         # targets the success rule confirmed on observed scores
    coverage: float
    acr: float
    vera: float               # num_enhanced / num_targets (eq. 16 with the one success rule)
    mean_confidence: float    # mean over covered targets of their best current camera score
    num_enhanced_noise_free: int = 0   # the same rule on noise-free expected scores
    vera_noise_free: float = 0.0


class World:
    """A scenario brought to life. ``reset(seed)`` restores the initial state; ``command`` starts
    head motion, ``advance(dt)`` moves time on, the rest observes. ``rule`` is the success rule
    (``world.success_rule``) that ``enhanced()``, truth and metrics apply to every frame."""

    def __init__(self, scenario: Scenario, seed: int | None = None,
                 params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                 rule: SuccessRule = DEFAULT_RULE):
        if not isinstance(rule, SuccessRule):
            raise TypeError(f'rule: must be a ptz_common.success.SuccessRule (got {type(rule).__name__})')
        self.scenario = scenario
        self.params = params
        self.success_rule = rule
        self.camera_ids = tuple(c.id for c in scenario.cameras)
        self.target_ids = tuple(t.id for t in scenario.targets)
        self.num_cameras = len(scenario.cameras)
        self.num_targets = len(scenario.targets)
        self.cam = CameraArrays.from_specs(scenario.cameras)
        self.tgt = TargetArrays.from_specs(scenario.targets)
        self.occ = OccluderArrays.from_specs(scenario.occluders)
        self._occ_cache = OcclusionCache(self.cam.position, self.occ)   # poles and occluders are static
        self.bounds = np.asarray(scenario.bounds, dtype=np.float64)
        self.image_sizes = [c.image_size for c in scenario.cameras]
        self.paths = PathArrays.from_specs(scenario.targets)
        self._straight = self.paths.count == 0
        self._moving = bool(np.any(self.tgt.speed > 0))
        self._index = {cid: i for i, cid in enumerate(self.camera_ids)}
        self._max_rate = self.cam.max_rate.tolist()
        self.frame_rates = np.asarray([c.frame_rate for c in scenario.cameras], dtype=np.float64)
        # Finite head acceleration (CameraSpec.max_*_accel); None = every axis instant, the
        # integrator's piecewise-linear path.
        self._accel = None if np.all(np.isinf(self.cam.accel)) else self.cam.accel
        self._cam_pos = self.cam.position.tolist()
        # The static half of every PtzState (limits, mount, id), built once: head_state() runs
        # per camera per published frame and per env step.
        self._state_static = [dict(
            pan_min=c.pan_limits[0], pan_max=c.pan_limits[1], tilt_min=c.tilt_limits[0],
            tilt_max=c.tilt_limits[1], zoom_min=c.zoom_limits[0], zoom_max=c.zoom_limits[1],
            max_pan_rate=c.max_pan_rate, max_tilt_rate=c.max_tilt_rate, mount_x=c.position[0],
            mount_y=c.position[1], mount_z=c.height, mount_yaw=c.mount_yaw, camera_id=c.id,
            status=STATUS_OK, status_message=STATUS_MESSAGE) for c in scenario.cameras]
        self._aspect = (self.cam.sensor_h / self.cam.sensor_w).tolist()
        self._fov_law = list(zip(self.cam.log_tan_wide.tolist(), self.cam.log_tan_slope.tolist(),
                                 self.cam.lo[:, 2].tolist()))
        self.rng = np.random.default_rng(seed)
        self.reset(seed)

    # ------------------------------------------------------------------ state

    def reset(self, seed: int | None = None) -> None:
        """Initial state of the scenario, and its frame 0. A seed sets the noise (``noise_seed``
        = seed); None draws the next episode's from the stream the last seed started."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self.noise_seed = crn.seed_key(seed)
        else:
            self.noise_seed = int(self.rng.integers(0, 2 ** 63))
        s = self.scenario
        self.head = HeadArrays.at([[c.pan, c.tilt, math.log(c.zoom)] for c in s.cameras])
        self.presets: list[dict] = [dict() for _ in s.cameras]
        self.xy = np.asarray([t.position for t in s.targets], dtype=np.float64).reshape(-1, 2)
        self.speed = self.tgt.speed.copy()
        self.vel, self.heading = initial_velocity(
            self.xy, np.asarray([t.heading for t in s.targets], dtype=np.float64), self.speed, self.paths)
        self._path_state = PathState.start(self.paths)
        self.time = 0.0
        self.step_count = 0
        self._geo = None
        self._occluded = self._compute_occlusion()
        self._occ_stale = np.zeros(self._occluded.shape, dtype=bool)
        self.best = np.zeros(self.num_targets)
        self._coverage_sum = 0.0
        C, T = self.num_cameras, self.num_targets
        self._streak = np.zeros((C, T), dtype=np.int64)
        self._streak_nf = np.zeros((C, T), dtype=np.int64)
        self._enhanced = np.zeros(T, dtype=bool)
        self._enhanced_nf = np.zeros(T, dtype=bool)
        self._enhanced_at = np.full(T, np.nan)           # s: the frame that confirmed it
        self.frames_taken = 0                            # frame instants since reset, frame 0 included
        self._frame_index = np.zeros(C, dtype=np.int64)  # each camera's latest frame
        self._frames: list = [None] * C                  # each camera's latest frame's View
        self._frame_pose = self.head.pos.copy()          # head pose at each camera's latest frame
        self._frame_score = np.zeros((C, T))
        self._observed = np.zeros((C, T))
        # Stationary start: frame 0's noise is a plain standard-normal draw.
        self._noise = crn.standard_normal(self.noise_seed, np.arange(C), T, self._frame_index, 5)
        self._det_cache: dict = {}      # camera -> (frame view, detections) of its latest frame
        self._view = None
        self._take_frame(np.ones(C, dtype=bool), first=True)

    def camera_index(self, camera: int | str) -> int:
        if isinstance(camera, str):
            if camera not in self._index:
                raise KeyError(f'unknown camera {camera!r} (have {list(self.camera_ids)})')
            return self._index[camera]
        if not 0 <= camera < self.num_cameras:
            raise IndexError(f'camera index {camera} out of range 0..{self.num_cameras - 1}')
        return int(camera)

    def command(self, cam_index: int | str, cmd: HeadCommand) -> None:
        """Start ``cmd`` (a ``ptz_common.command.HeadCommand``) on a head, clamped to its limits.
        Raises CommandError (head unchanged) for invalid commands."""
        c = self.camera_index(cam_index)
        apply_command(self.head, c, cmd, self.cam.lo, self.cam.hi, self.cam.max_rate, self.presets[c],
                      self._accel)
        if cmd.mode == MODE_STOP:
            self._view = None

    def velocity(self, cam_index: int, pan_rate: float, tilt_rate: float, zoom_rate: float,
                 duration: float) -> None:
        """Same as ``command(cam, HeadCommand.velocity(...))`` without building a command: the
        envs' and trainers' hot path. Rates are clamped to the head's limits as for a command."""
        if not (math.isfinite(pan_rate) and math.isfinite(tilt_rate) and math.isfinite(zoom_rate)
                and math.isfinite(duration) and duration > 0):
            raise CommandError(f'velocity: rates must be finite and duration > 0 '
                               f'(got {pan_rate}, {tilt_rate}, {zoom_rate}, {duration})')
        c = self.camera_index(cam_index)
        mx = self._max_rate[c]
        rates = (min(max(pan_rate, -mx[0]), mx[0]), min(max(tilt_rate, -mx[1]), mx[1]),
                 min(max(zoom_rate * mx[2], -mx[2]), mx[2]))
        h = self.head
        h.mode[c] = [AXIS_VELOCITY if r != 0 else AXIS_IDLE for r in rates]
        h.rate[c] = rates
        h.remaining[c] = [duration if r != 0 else 0.0 for r in rates]

    def advance(self, dt: float) -> None:
        """Move time on by ``dt`` s: heads slew/zoom exactly, targets move, and every camera takes
        each of its frames that falls inside (``frame_rate``), at that instant."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt >= 0):
            raise ValueError(f'dt: must be a finite number >= 0 (got {dt!r})')
        end = self.time + dt
        if dt > 0:
            while True:
                due_at = (self._frame_index + 1) / self.frame_rates
                t = float(due_at.min())
                if t > end + FRAME_TOLERANCE:
                    break
                self._move(t - self.time)
                self.time = t
                self._take_frame(due_at <= t + FRAME_TOLERANCE)
            if end > self.time:
                self._move(end - self.time)
                self.time = end
        self.step_count += 1

    def next_frame_time(self, cam_index: int | str | None = None) -> float:
        """When the next frame of a camera (None: of any camera) is taken, s of world time."""
        due = (self._frame_index + 1) / self.frame_rates
        return float(due.min() if cam_index is None else due[self.camera_index(cam_index)])

    def frame_time(self, cam_index: int | str) -> float:
        """When the camera's latest frame (what ``detections`` shows) was taken."""
        c = self.camera_index(cam_index)
        return float(self._frame_index[c] / self.frame_rates[c])

    def frame_index(self, cam_index: int | str) -> int:
        """The index k of the camera's latest frame (taken at k / frame_rate s)."""
        return int(self._frame_index[self.camera_index(cam_index)])

    def _move(self, dt: float) -> None:
        """Heads and targets ``dt`` s on, no frame taken."""
        if dt <= 0:
            return
        if self._moving:
            n = max(1, math.ceil(dt / MAX_SUBSTEP - 1e-9))
            if np.any(self._straight & (self.speed > 0)):
                for _ in range(n):
                    move_straight(self.xy, self.vel, self.heading, self.bounds, dt / n, self._straight)
            move_paths(self.xy, self.vel, self.heading, self.speed, self.paths, self._path_state, dt)
            self._geo = None
            # Moved targets' occlusion is redone lazily, for the pairs some frame shows.
            self._occ_stale |= (self.speed > 0)[None, :]
        advance_heads(self.head, self.cam.lo, self.cam.hi, dt, self._accel)
        self._view = None

    def set_target_state(self, target_id: int, position=None, heading=None, speed=None) -> None:
        """Move or re-aim a target (tests, scripted scenes); the world keeps simulating it."""
        i = self.target_ids.index(target_id)
        if position is not None:
            self.xy[i] = position
        if heading is not None:
            self.heading[i] = heading
        if speed is not None:
            self.speed[i] = float(speed)
        # A path target waiting at a waypoint stands still until its pause is over.
        waiting = not self._straight[i] and self._path_state.wait[i] > 0
        sp = 0.0 if waiting else float(self.speed[i])
        self.vel[i] = sp * np.array([math.cos(self.heading[i]), math.sin(self.heading[i])])
        self._moving = bool(np.any(self.speed > 0))
        self._geo = None
        self._occluded = self._compute_occlusion()
        self._occ_stale[:] = False
        self._view = None
        self._retake()

    def set_head_pose(self, cam_index: int | str, pan: float, tilt: float, zoom: float,
                      rates: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Put a head at a pose (a recorded PtzState, a picture), every axis idle. ``rates``
        (pan, tilt rad/s, zoom as PtzState.zoom_rate: fraction of full speed) are the speeds
        the frame was taken at: they only set the motion smear of views and detections. Not
        clamped to the head's limits: a recording shows where the head was."""
        c = self.camera_index(cam_index)
        values = (pan, tilt, zoom, *rates)
        if len(rates) != 3 or not all(math.isfinite(v) for v in values) or zoom <= 0:
            raise ValueError(f'set_head_pose: pan, tilt, zoom > 0 and three rates must be finite '
                             f'(got {pan}, {tilt}, {zoom}, {rates})')
        h = self.head
        h.pos[c] = (pan, tilt, math.log(zoom))
        h.target[c] = h.pos[c]
        h.mode[c] = AXIS_IDLE
        h.rate[c] = 0.0
        h.remaining[c] = 0.0
        h.current[c] = (rates[0], rates[1], rates[2] * self._max_rate[c][2])
        h.still[c] = [0.0 if r else math.inf for r in h.current[c]]
        self._view = None
        self._retake()

    def _compute_occlusion(self) -> np.ndarray:
        return self._occ_cache.fraction(self.xy, self.heading, self.tgt.size)

    def _occlusion_for(self, pairs: np.ndarray) -> np.ndarray:
        """(C, T) occluded fractions, exact on ``pairs``: the stale ones (a target moved since
        they were computed) among them are redone, the others keep their value."""
        todo = pairs & self._occ_stale
        if todo.any():
            self._occluded = self._occ_cache.fraction(self.xy, self.heading, self.tgt.size,
                                                      self._occluded, pairs=todo)
            self._occ_stale &= ~todo
        return self._occluded

    def occluded_fraction(self) -> np.ndarray:
        """(C, T) fraction of each target hidden from each camera now, every pair exact."""
        return self._occlusion_for(np.ones_like(self._occ_stale)).copy()

    def _take_frame(self, due: np.ndarray, first: bool = False) -> None:
        """The cameras ``due`` take a frame now: its noise, scores and detections, the success
        rule's streaks, best scores, and the coverage of this instant."""
        v = self.view()
        idx = np.flatnonzero(due)
        if not first:
            # [score, cx, cy, width, height] per pair, AR(1) over the camera's frame interval:
            # box jitter is as correlated as the score (same pose, same background).
            k = self._frame_index[idx] + 1
            eps = crn.standard_normal(self.noise_seed, idx, self.num_targets, k, 5)
            rho_dt = (1.0 / self.frame_rates[idx])[:, None, None]
            self._noise[idx] = conf_model.ar1_noise(self._noise[idx], eps, rho_dt,
                                                    self.params.noise_correlation_time)
            self._frame_index[idx] = k
        self._score_rows(v, idx)
        rule = self.success_rule
        self._streak[idx] = rule.update(self._streak[idx], self._observed[idx])
        self._streak_nf[idx] = rule.update(self._streak_nf[idx], v.expected[idx])
        if self.num_targets:
            now = rule.confirmed(self._streak[idx]).any(axis=0) & ~self._enhanced
            self._enhanced_at[now] = self.time
            self._enhanced |= now
            self._enhanced_nf |= rule.confirmed(self._streak_nf[idx]).any(axis=0)
            self.best = np.maximum(self.best, v.expected[idx].max(axis=0))
        self._last_coverage = self._coverage(v)
        self._coverage_sum += self._last_coverage
        self.frames_taken += 1

    def _score_rows(self, v: View, idx: np.ndarray) -> None:
        """Scores and detections of the cameras ``idx`` from view ``v`` and their noise."""
        score = conf_model.noisy_confidence(v.expected[idx], self._noise[idx, :, 0], self.params)
        self._frame_score[idx] = score
        self._observed[idx] = np.where(v.in_view[idx] & (score >= self.params.detect_threshold), score, 0.0)
        self._frame_pose[idx] = self.head.pos[idx]
        for c in idx.tolist():
            self._frames[c] = v
            self._det_cache.pop(c, None)

    def _retake(self) -> None:
        """The latest frames shot again at the state now, with their noise (a pose set by hand:
        tests and pictures); the success rule counts only frames of the clock."""
        self._score_rows(self.view(), np.arange(self.num_cameras))

    def observed_confidence(self) -> np.ndarray:
        """(C, T) what the detector reports in each camera's latest frame: the noisy score where
        the target is detected (in view and score >= detect_threshold), 0 where it is missed or
        out of view."""
        return self._observed.copy()

    def streaks(self, noise_free: bool = False) -> np.ndarray:
        """(C, T) consecutive frames, up to now, whose observed score (``noise_free``: expected
        score) reached the rule's threshold."""
        return (self._streak_nf if noise_free else self._streak).copy()

    def enhanced(self) -> np.ndarray:
        """(T,) bool: the success rule held for the target on some camera's observed scores
        at some frame since reset (the simulator's VERA)."""
        return self._enhanced.copy()

    def frame_coverage(self) -> tuple[float, int, float]:
        """(sum, count, last): the coverage (share of targets some camera detects) summed over
        every frame instant since reset, how many there were, and the latest one's; ``ACR_time``
        of a window is the sum's growth over the count's."""
        return self._coverage_sum, self.frames_taken, self._last_coverage

    def enhanced_at(self) -> np.ndarray:
        """(T,) world time of the frame at which each target became enhanced (NaN: not yet)."""
        return self._enhanced_at.copy()

    def enhanced_noise_free(self) -> np.ndarray:
        """(T,) bool: the same rule on the noise-free expected scores (reported beside VERA)."""
        return self._enhanced_nf.copy()

    def _visible(self, v: View) -> np.ndarray:
        return v.in_view & (v.expected >= self.params.detect_threshold)

    def _coverage(self, v: View) -> float:
        if not self.num_targets:
            return 1.0
        return np.count_nonzero(self._visible(v).any(axis=0)) / self.num_targets

    # ------------------------------------------------------------------ observation

    def view(self) -> View:
        """All camera x target pairs now, the continuous state (cached until the next
        advance/command); a camera's latest frame is ``frame_view``."""
        if self._view is None:
            if self._geo is None:
                self._geo = pair_geometry(self.cam, self.tgt, self.xy, self.heading)
            self._view = compute_view(self.cam, self.head, self.tgt, self._geo, self.vel,
                                      self._occlusion_for, self.scenario.visibility_km, self.params)
        return self._view

    def head_state(self, cam_index: int | str) -> HeadState:
        """The head's PtzState now, complete: pose, rates, fields of view, limits, mount,
        camera id, stamp (world time, s) and status OK / "simulated"."""
        c = self.camera_index(cam_index)
        pan, tilt, lz = self.head.pos[c].tolist()
        cur = self.head.current[c].tolist()
        ltw, slope, lz0 = self._fov_law[c]
        th = float(tan_half_hfov_loglinear(ltw, slope, lz, lz0))
        return HeadState(pan=pan, tilt=tilt, zoom=math.exp(lz), pan_rate=cur[0], tilt_rate=cur[1],
                         zoom_rate=cur[2] / self._max_rate[c][2],
                         hfov=2 * math.atan(th), vfov=2 * math.atan(th * self._aspect[c]),
                         moving=any(x != 0 for x in cur), stamp=self.time,
                         **self._state_static[c])

    def frame_view(self, cam_index: int | str) -> View:
        """The View the camera's latest frame was taken from (all pairs of that instant)."""
        return self._frames[self.camera_index(cam_index)]

    def expected_confidence(self, cam_index: int) -> np.ndarray:
        """Noise-free confidence of every target (scenario order) in this camera; 0 out of view."""
        return self.view().expected[self.camera_index(cam_index)].copy()

    def detections(self, cam_index: int) -> list[SimDetection]:
        """This frame's modelled detections: noisy scores and boxes, misses below the threshold."""
        c = self.camera_index(cam_index)
        v, p = self._frames[c], self.params
        cached = self._det_cache.get(c)
        if cached is not None:       # same frame: same boxes
            return list(cached)
        n = self._noise[c]
        score = self._frame_score[c]
        hit = np.flatnonzero(v.in_view[c] & (score >= p.detect_threshold))
        if hit.size == 0:
            self._det_cache[c] = []
            return []
        iw, ih = self.image_sizes[c]
        sx = iw / self.cam.sensor_w[c]
        sy = ih / self.cam.sensor_h[c]
        u0, u1, v0, v1 = v.u0[c, hit], v.u1[c, hit], v.v0[c, hit], v.v1[c, hit]
        bw, bh = (u1 - u0), (v1 - v0)
        cx = 0.5 * (u0 + u1) + p.box_noise * bw * n[hit, 1]
        cy = 0.5 * (v0 + v1) + p.box_noise * bh * n[hit, 2]
        bw = bw * np.exp(p.box_noise * n[hit, 3])
        bh = bh * np.exp(p.box_noise * n[hit, 4])
        # Keep the noisy box inside the image, as a detector's boxes are.
        x0 = np.clip((cx - bw / 2) * sx, 0, iw)
        x1 = np.clip((cx + bw / 2) * sx, 0, iw)
        y0 = np.clip((cy - bh / 2) * sy, 0, ih)
        y1 = np.clip((cy + bh / 2) * sy, 0, ih)
        out = []
        targets = self.scenario.targets
        for k, i in enumerate(hit.tolist()):
            w_, h_ = float(x1[k] - x0[k]), float(y1[k] - y0[k])
            cxk, cyk = float(x0[k] + x1[k]) / 2, float(y0[k] + y1[k]) / 2
            out.append(SimDetection(
                truth_id=targets[i].id, class_name=targets[i].class_name,
                confidence=float(score[i]), cx=cxk, cy=cyk, width=w_, height=h_,
                truncated=bool(v.truncated[c, i]), image_width=iw, image_height=ih,
                x_offset=cxk / iw - 0.5, y_offset=cyk / ih - 0.5, area_ratio=w_ * h_ / (iw * ih),
                expected_confidence=float(v.expected[c, i]), occluded=float(v.occluded[c, i])))
        self._det_cache[c] = out
        return list(out)

    def detections_with_rays(self, cam_index: int | str, image_size: tuple[int, int] | None = None) -> list[Detection]:
        """This frame's detections as the workspace's ``Detection`` with rays: what sim_node
        publishes (``to_detection`` + ``ptz_common.detection.annotate_rays`` on the head state),
        computed in one vectorised ray cast instead of one per box (the envs' hot path)."""
        c = self.camera_index(cam_index)
        sims = self.detections(c)
        if not sims:
            return []
        dets = [d.to_detection(image_size) for d in sims]
        iw, ih = dets[0].image_width, dets[0].image_height
        n = len(dets)
        u = np.empty(2 * n)
        v = np.empty(2 * n)
        for k, d in enumerate(dets):
            u[k] = u[n + k] = d.cx
            v[k], v[n + k] = d.cy, d.cy + d.height / 2
        # Rays from the pose the frame was taken at, which the head may have left since.
        axes, fx, fy, _, _ = self.optics(c, (iw, ih), pose=self._frame_pose[c])
        b, e, g, hits = pixel_rays(u, v, self.cam.position[c], axes, fx, iw, ih, fy)
        out = []
        for k, d in enumerate(dets):
            # A box cut by the bottom border has no reliable foot (as annotate_rays).
            foot = (float(g[n + k, 0]), float(g[n + k, 1]), 0.0) if v[n + k] < ih - 1.0 and hits[n + k] else None
            out.append(d.with_(bearing=float(b[k]), elevation=float(e[k]), ground=foot))
        return out

    def visible_matrix(self) -> np.ndarray:
        """(C, T) bool: camera can detect target now (in view, expected score >= threshold)."""
        return self._visible(self.view())

    def truth(self) -> Truth:
        v = self.view()
        vis = self._visible(v)
        targets = []
        for i, t in enumerate(self.scenario.targets):
            sp = float(np.hypot(*self.vel[i]))
            targets.append(TruthTarget(
                id=t.id, class_name=t.class_name, position=(float(self.xy[i, 0]), float(self.xy[i, 1])),
                heading=float(self.heading[i]), speed=sp, size=tuple(t.size), difficulty=t.difficulty,
                visible_in=tuple(self.camera_ids[c] for c in np.flatnonzero(vis[:, i])),
                confidence=tuple(float(x) for x in v.expected[:, i]),
                best_confidence=float(self.best[i]), enhanced=bool(self._enhanced[i]),
                enhanced_noise_free=bool(self._enhanced_nf[i])))
        return Truth(step=self.step_count, time=self.time, scenario=self.scenario.name,
                     camera_ids=self.camera_ids, targets=tuple(targets))

    def metrics(self) -> Metrics:
        v = self.view()
        vis = self._visible(v)
        covered = vis.any(axis=0)
        n = self.num_targets
        enhanced = int(np.count_nonzero(self._enhanced))
        enhanced_nf = int(np.count_nonzero(self._enhanced_nf))
        score = np.where(vis, v.expected, 0.0).max(axis=0) if n else np.zeros(0)
        return Metrics(step=self.step_count, num_targets=n, num_covered=int(covered.sum()),
                       num_enhanced=enhanced, coverage=float(covered.mean()) if n else 1.0,
                       acr=self._coverage_sum / self.frames_taken,
                       vera=enhanced / n if n else 1.0,
                       mean_confidence=float(score[covered].mean()) if covered.any() else 0.0,
                       num_enhanced_noise_free=enhanced_nf,
                       vera_noise_free=enhanced_nf / n if n else 1.0)

    # ------------------------------------------------------------------ geometry helpers

    def optics(self, cam_index: int, image_size: tuple[int, int] | None = None, pose=None):
        """(axes, fx, fy, width, height) of a camera now: optical-frame axes (rows right, down,
        forward in world coordinates) and focal lengths in pixels of an image of ``image_size``
        (default: the camera's topic image size). Boxes and renderings scale the sensor image
        to that size, so fx != fy only when the aspect ratios differ."""
        c = self.camera_index(cam_index)
        iw, ih = image_size or self.image_sizes[c]
        pos = self.head.pos[c] if pose is None else pose
        pan, tilt = float(pos[0]), float(pos[1])
        # ptz_common.camera_model.basis, written out for one head (numpy's per-call cost on
        # scalars would dominate every ray cast of the envs).
        yaw = float(self.cam.mount_yaw[c]) + pan
        cy, sy, ct, st = math.cos(yaw), math.sin(yaw), math.cos(tilt), math.sin(tilt)
        axes = np.array([[sy, -cy, 0.0], [st * cy, st * sy, -ct], [ct * cy, ct * sy, st]])
        fx, fy = self.focal_lengths(c, (iw, ih), log_zoom=float(pos[2]))
        return axes, fx, fy, iw, ih

    def focal_lengths(self, cam_index: int | str, image_size: tuple[int, int] | None = None,
                      log_zoom: float | None = None) -> tuple[float, float]:
        """(fx, fy) in pixels of an image of ``image_size`` (default: the topic image) now, as
        ``optics`` gives them, without building the axes (scalar maths for hot paths)."""
        c = self.camera_index(cam_index)
        iw, ih = image_size or self.image_sizes[c]
        ltw, slope, lz0 = self._fov_law[c]
        lz = float(self.head.pos[c, 2]) if log_zoom is None else log_zoom
        th = float(tan_half_hfov_loglinear(ltw, slope, lz, lz0))
        f = 0.5 * float(self.cam.sensor_w[c]) / th
        return f * iw / float(self.cam.sensor_w[c]), f * ih / float(self.cam.sensor_h[c])

    def project(self, cam_index: int, points, image_size: tuple[int, int] | None = None):
        """World points (..., 3) -> (u, v, in_front) pixels of the camera's image (or ``image_size``)."""
        c = self.camera_index(cam_index)
        axes, fx, fy, iw, ih = self.optics(c, image_size)
        return project_points(points, self.cam.position[c], axes, fx, iw, ih, fy)

    def pixel_ray(self, cam_index: int, u, v, image_size: tuple[int, int] | None = None):
        """(bearing, elevation, ground_point, hits_ground) of the ray through pixel (u, v): world
        yaw and elevation in rad, the ground point (x, y, 0) where the ray meets z = 0 (NaN if not)."""
        c = self.camera_index(cam_index)
        axes, fx, fy, iw, ih = self.optics(c, image_size)
        return pixel_rays(u, v, self.cam.position[c], axes, fx, iw, ih, fy)

    def bearing_to(self, cam_index: int, point) -> tuple[float, float]:
        """World (bearing, elevation) in rad from a camera's optical centre to a world point."""
        c = self.camera_index(cam_index)
        p = point if len(point) == 3 else (point[0], point[1], 0.0)
        return bearing_to_point(self._cam_pos[c], p)

    def target_center(self, target_id: int) -> np.ndarray:
        """(x, y, z) of a target's box centre now."""
        i = self.target_ids.index(target_id)
        return np.array([self.xy[i, 0], self.xy[i, 1], 0.5 * self.tgt.size[i, 2]])

    def pan_tilt_towards(self, cam_index: int, point) -> tuple[float, float]:
        """Head (pan, tilt) that puts a world point on the optical axis (not clamped to limits)."""
        c = self.camera_index(cam_index)
        b, e = self.bearing_to(c, point)
        return wrap(b - float(self.cam.mount_yaw[c])), e
