"""``ceiling_motion``: the share of targets that some camera can bring to the success threshold
(0.9) at some frame of the episode, noise-free, following the targets' true paths, starting from
the cameras' start poses and within the heads' slew and zoom rates.

``ptz_lab.ceiling`` freezes every target at its start and lets any camera take any pose: no
bound for a target that walks behind a building, leaves a camera's reach or is only reachable
after a long slew. Here target t counts when some camera c, at some frame k of its clock
(``k / frame_rate`` s, the World's frame clock) no later than the episode budget, has a head pose
the head could be in at that instant whose expected (noise-free) confidence on t is >= the
threshold. At that instant the target is where the World puts it (``ptz_sim_node.motion``, the
World's own code, from the scenario's start), occluded as seen from the pole then, in the
scenario's haze.

It is an upper bound on what any policy on the World can enhance (noise-free), because every
step relaxes the simulated head:

- **Reach.** The World moves each axis (pan, tilt, ln zoom) with ``ptz_common.kinematics``:
  never faster than ``CameraSpec.max_pan_rate``, ``max_tilt_rate`` and ``zoom_time``'s ln-zoom
  rate, clamped to the limits, each axis on its own. So at time t axis a lies within
  ``[p0 - r t, p0 + r t]`` of its start ``p0`` (intersected with its limits); the search takes
  any pose in that box. Acceleration limits only make the real head slower, and ignoring them
  keeps the box a superset of where the head can be.
- **Blur.** The score takes the least motion blur any head could have on that frame: the pan
  follows the target's bearing rate as far as ``max_pan_rate`` allows (a still head, which
  ``ceiling`` assumes, blurs a fast vehicle that a tracking head does not), tilt and zoom are
  still, and the lens is focused (defocus after a zoom change only adds blur).
- **One frame.** The success rule asks for ``confirm_frames`` consecutive frames >= 0.9; here one
  frame suffices.

Noise: the bound is on the noise-free rule (``World.enhanced_noise_free``), exactly as
``ceiling``'s. Frame noise can lift an observed score over 0.9 on consecutive frames of a
target whose expected score stays just below, so the noisy rule can exceed it by such luck.

Search. The best pose inside a box is ``ceiling.best_in_boxes``, the frozen ceiling's own search
(a zoom grid over the box at the aim nearest the target, then finer zooms times small aim
offsets, every candidate through ``view.compute_view``), so once the box covers a head's whole
range a static target scores exactly what ``ceiling`` gives it. Like ``ceiling``, it is a search
over poses; its grid can miss the true optimum only by its resolution. Frames are searched in
time order, a few per vectorised call, and a target is settled at its first frame >= the
threshold. Exact pruning skips (camera, frame) pairs no pose can lift to the threshold: the best
c_max x size term x close-up penalty over every box height (``_size_bound``; haze of that
instant's distance) times that instant's occlusion term is already below it. A static target
stops once every head's box covers its whole range (later frames are the same frame).

Cost (2 shared cores, 30 s budget at 10 Hz): about 0.1 s per base and 0.15 s per complex
scenario, 19 s per 64-target, 32-camera scale scenario (no pruning applies to far cameras in
clear air). A target never reached is searched over every frame of the budget: about 0.7 ms
per camera per frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptz_common.angles import wrap_array
from ptz_common.success import DONE_CONFIDENCE
from ptz_sim_node import confidence as conf_model
from ptz_sim_node.geometry import CameraArrays, TargetArrays
from ptz_sim_node.motion import PathArrays, PathState, initial_velocity, move_paths, move_straight
from ptz_sim_node.occlusion import OccluderArrays, OcclusionCache
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.view import PairGeometry, pair_geometry
from ptz_sim_node.world import FRAME_TOLERANCE, MAX_SUBSTEP

from .ceiling import AIM_OFFSETS, REFINE_GRID, ZOOM_GRID, best_in_boxes

CHUNK_FRAMES = 25        # frame instants per chunk: a settled target stops the search early
MAX_POSES = 60_000       # candidate poses per best_in_boxes call (memory)
SEARCH_FRAMES = 4        # instants per best_in_boxes call


@dataclass(frozen=True)
class MotionCeiling:
    """Per target (the order asked for): ``reachable`` at the threshold; ``first_time``, the
    earliest frame (s) at which some camera can bring it there (nan: never within the budget)
    and ``camera`` that camera's index (-1: none); ``best``, the score at that frame, or for a
    target never reached the best over the frames searched (frames whose bound is already under
    the threshold are skipped, so for those only the comparison with the threshold is exact)."""
    reachable: np.ndarray
    first_time: np.ndarray
    camera: np.ndarray
    best: np.ndarray
    threshold: float
    budget: float


def frame_instants(frame_rates: np.ndarray, budget: float):
    """The World's frame clock up to ``budget`` s: yields (time, due (C,) bool) for every instant
    at which some camera takes a frame, frame 0 (the reset) first, as ``World.advance`` walks it."""
    C = frame_rates.shape[0]
    index = np.zeros(C, dtype=np.int64)
    yield 0.0, np.ones(C, dtype=bool)
    while True:
        due_at = (index + 1) / frame_rates
        t = float(due_at.min())
        if t > budget + FRAME_TOLERANCE:
            return
        due = due_at <= t + FRAME_TOLERANCE
        index[due] += 1
        yield t, due


class TargetTracks:
    """Where the World puts targets over time: their start state and the World's motion code
    (``ptz_sim_node.motion``, with the World's bounce substeps), advanced to increasing times.
    Targets do not interact, so any subset moves as it does among the others."""

    def __init__(self, scenario: Scenario, indices):
        specs = [scenario.targets[i] for i in indices]
        self.bounds = np.asarray(scenario.bounds, dtype=np.float64)
        self.speed = np.asarray([t.speed for t in specs], dtype=np.float64)
        self.paths = PathArrays.from_specs(specs)
        self.straight = self.paths.count == 0
        self.xy = np.asarray([t.position for t in specs], dtype=np.float64).reshape(-1, 2)
        self.vel, self.heading = initial_velocity(
            self.xy, np.asarray([t.heading for t in specs], dtype=np.float64), self.speed, self.paths)
        self.state = PathState.start(self.paths)
        self.time = 0.0

    def advance_to(self, t: float) -> None:
        dt = t - self.time
        if dt <= 0:
            return
        if np.any(self.speed > 0):
            if np.any(self.straight & (self.speed > 0)):
                n = max(1, math.ceil(dt / MAX_SUBSTEP - 1e-9))
                for _ in range(n):
                    move_straight(self.xy, self.vel, self.heading, self.bounds, dt / n, self.straight)
            move_paths(self.xy, self.vel, self.heading, self.speed, self.paths, self.state, dt)
        self.time = t


def _size_bound(params: conf_model.ConfidenceParams, image_h, difficulty, haze_depth, pieces: int = 16):
    """Upper bound of c_max x size term x close-up penalty over every box height. The size term
    grows with the height and the penalty falls, so on each piece [a, b] of the penalty's ramp
    (close_start x image height to the image height) the product is at most size(b) x close(a);
    below the ramp it is at most size(ramp start), above it at most 1 - close_drop."""
    shape = np.broadcast_shapes(np.shape(image_h), np.shape(difficulty), np.shape(haze_depth))
    ramp = np.linspace(0.0, 1.0, pieces + 1).reshape((-1,) + (1,) * len(shape))
    edges = np.asarray(image_h) * (params.close_start + (1.0 - params.close_start) * ramp)
    size = conf_model.size_term(edges, difficulty, params, haze_depth)
    close = 1.0 - params.close_drop * ramp
    best = np.maximum(size[0], (size[1:] * close[:-1]).max(axis=0))
    return params.c_max * np.maximum(best, 1.0 - params.close_drop)


def _check(scenario: Scenario, budget: float, threshold: float) -> None:
    if not scenario.targets:
        raise ValueError(f'ceiling_motion: scenario {scenario.name!r} has no targets; the share '
                         f'of targets reached is undefined')
    if isinstance(budget, bool) or not isinstance(budget, (int, float)) or not math.isfinite(budget) \
            or budget < 0:
        raise ValueError(f'ceiling_motion: budget must be a finite number of seconds >= 0 (got {budget!r})')
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f'ceiling_motion: threshold must be in (0, 1] (got {threshold!r})')


def frame_scores(scenario: Scenario, cam: CameraArrays, tgt: TargetArrays, xy, heading, vel,
                 occluded, lo, hi, due, params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                 threshold: float = DONE_CONFIDENCE, first_only: bool = False) -> np.ndarray:
    """(N, C) best noise-free confidence of one target (``tgt``, T = 1) at N instants, per camera,
    over the head poses in the boxes ``lo``..``hi`` (N, C, 3); 0 where the camera takes no frame
    (``due`` (N, C) False) or where no pose can reach ``threshold`` (the pruning bound).
    ``xy`` (N, 2), ``heading`` (N,), ``vel`` (N, 2): the target then; ``occluded`` (N, C).
    ``first_only``: stop after the first instant that reaches ``threshold`` (the later ones
    stay 0)."""
    N, C = due.shape
    one = TargetArrays(size=np.broadcast_to(tgt.size, (N, 1, 3)), difficulty=tgt.difficulty,
                       speed=tgt.speed, is_vehicle=tgt.is_vehicle)
    geo = pair_geometry(cam, one, xy[:, None], heading[:, None])               # (N, C, 1)
    vis = scenario.visibility_km
    depth = conf_model.haze_optical_depth(geo.distance[..., 0], vis) if math.isfinite(vis) else 0.0
    bound = _size_bound(params, cam.sensor_h, tgt.difficulty[0], depth) * \
        np.clip(1.0 - occluded, 0.0, 1.0) ** params.occlusion_power
    live = due & (bound >= threshold)
    score = np.zeros((N, C))
    rows = np.flatnonzero(live.any(axis=1))
    if rows.size == 0:
        return score
    rx, ry, g2 = geo.rx[..., 0], geo.ry[..., 0], geo.g2[..., 0]
    # Start the search at the box pose nearest the target's box centre: for the pan, the
    # representative (mod 2 pi) of its bearing closest to the box's pan interval, clamped.
    pan = wrap_array(np.arctan2(ry, rx) - cam.mount_yaw)
    reps = pan[None] + np.array([-2 * math.pi, 0.0, 2 * math.pi])[:, None, None]
    gap = np.maximum(lo[None, ..., 0] - reps, 0.0) + np.maximum(reps - hi[None, ..., 0], 0.0)
    pan = np.take_along_axis(reps, np.argmin(gap, axis=0)[None], 0)[0]
    tilt = np.arctan2(0.5 * tgt.size[0, 2] - cam.position[:, 2], np.sqrt(g2))
    aim = np.stack([np.clip(pan, lo[..., 0], hi[..., 0]), np.clip(tilt, lo[..., 1], hi[..., 1])], -1)
    # The least blur: a head panning with the target's bearing rate (compute_view's), as far as
    # its pan rate goes.
    bearing_rate = (rx * vel[:, 1:2] - ry * vel[:, 0:1]) / np.maximum(g2, 1e-6)
    pan_rate = np.clip(bearing_rate, -cam.max_rate[:, 0], cam.max_rate[:, 0])
    # A few frames per call, in time order, up to the first that reaches the threshold: the
    # ones after it do not matter, and a call of a few frames is already vectorised enough.
    step = max(1, min(SEARCH_FRAMES, MAX_POSES // (C * (ZOOM_GRID + REFINE_GRID * len(AIM_OFFSETS) ** 2))))
    for a in range(0, rows.size, step):
        r = rows[a:a + step]
        g = PairGeometry(corners=geo.corners[r], size=geo.size, rx=geo.rx[r], ry=geo.ry[r],
                         g2=geo.g2[r], distance=geo.distance[r])
        score[r] = np.where(live[r], best_in_boxes(
            cam, TargetArrays(size=one.size[r], difficulty=tgt.difficulty, speed=tgt.speed,
                              is_vehicle=tgt.is_vehicle),
            g, vel[r, None], occluded[r, :, None], vis, params, lo[r], hi[r], aim[r], pan_rate[r]), 0.0)
        if first_only and (score[r] >= threshold).any():
            break
    return score


def scenario_ceiling_motion(scenario: Scenario, budget: float,
                            params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                            threshold: float = DONE_CONFIDENCE, targets=None) -> MotionCeiling:
    """Which targets of ``scenario`` some camera can bring to ``threshold`` (noise-free) at some
    frame within ``budget`` s, on their true paths, from the cameras' start poses at the heads'
    rates (module docstring). ``targets``: scenario indices to decide (default all)."""
    _check(scenario, budget, threshold)
    T = len(scenario.targets)
    idx = list(range(T)) if targets is None else [int(i) for i in targets]
    if not idx or any(not 0 <= i < T for i in idx):
        raise ValueError(f'ceiling_motion: targets {list(targets)} must be indices in 0..{T - 1}')
    cams = scenario.cameras
    cam = CameraArrays.from_specs(cams)
    tgt = TargetArrays.from_specs([scenario.targets[i] for i in idx])
    start = np.asarray([[c.pan, c.tilt, math.log(c.zoom)] for c in cams], dtype=np.float64)
    rate = cam.max_rate
    # From its own saturated_at on, a head's box covers its whole range: the later frames of a
    # static target repeat the last one.
    saturated_at = np.max(np.maximum(start - cam.lo, cam.hi - start) / rate, axis=1)
    saturated_seen = np.zeros(len(cams), dtype=bool)
    occ_cache = OcclusionCache(cam.position, OccluderArrays.from_specs(scenario.occluders))
    tracks = TargetTracks(scenario, idx)
    moving = tracks.speed > 0
    n = len(idx)
    reachable, open_ = np.zeros(n, dtype=bool), np.ones(n, dtype=bool)
    first, camera, best = np.full(n, np.nan), np.full(n, -1, dtype=np.int64), np.zeros(n)

    def settle(times, due, xy, heading, vel):
        """Search one chunk of instants for every target still open."""
        t = times[:, None, None]
        # A head that starts outside a limit is clamped onto it by its first move: the box
        # keeps the start as well.
        lo = np.minimum(start, np.maximum(cam.lo, start - rate * t))          # (N, C, 3)
        hi = np.maximum(start, np.minimum(cam.hi, start + rate * t))
        occ = occ_cache.fraction(xy, heading, tgt.size)                      # (N, C, n)
        for j in np.flatnonzero(open_):
            one = TargetArrays(size=tgt.size[j:j + 1], difficulty=tgt.difficulty[j:j + 1],
                               speed=tgt.speed[j:j + 1], is_vehicle=tgt.is_vehicle[j:j + 1])
            score = frame_scores(scenario, cam, one, xy[:, j], heading[:, j], vel[:, j], occ[:, :, j],
                                 lo, hi, due, params, threshold, first_only=True)
            frame_best = score.max(axis=1)
            hit = np.flatnonzero(frame_best >= threshold)
            if hit.size:
                k = hit[0]
                reachable[j], open_[j] = True, False
                first[j], camera[j], best[j] = times[k], int(np.argmax(score[k])), frame_best[k]
            else:
                best[j] = max(best[j], float(frame_best.max()))
        if saturated_seen.all():
            open_[~moving] = False

    buf = []
    for time_, due in frame_instants(np.asarray([c.frame_rate for c in cams], dtype=np.float64), budget):
        tracks.advance_to(time_)
        buf.append((time_, due, tracks.xy.copy(), tracks.heading.copy(), tracks.vel.copy()))
        saturated_seen |= due & (time_ >= saturated_at)
        if len(buf) == CHUNK_FRAMES or (saturated_seen.all() and not moving[open_].any()):
            settle(*(np.asarray(x) for x in zip(*buf)))
            buf = []
            if not open_.any():
                break
    if buf and open_.any():
        settle(*(np.asarray(x) for x in zip(*buf)))
    return MotionCeiling(reachable=reachable, first_time=first, camera=camera, best=best,
                         threshold=threshold, budget=float(budget))


def target_ceiling_motion(scenario: Scenario, target_index: int, budget: float,
                          params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS,
                          threshold: float = DONE_CONFIDENCE) -> MotionCeiling:
    """``scenario_ceiling_motion`` of one target (scenario order): its fields have one entry."""
    if not 0 <= target_index < len(scenario.targets):
        raise IndexError(f'target_index: {target_index} out of range 0..{len(scenario.targets) - 1}')
    return scenario_ceiling_motion(scenario, budget, params, threshold, targets=[target_index])


def summary(results, threshold: float = DONE_CONFIDENCE) -> dict:
    """Share of targets reached over (label, scenario, MotionCeiling) triples, with the ones
    never reached as (label, target id, best) and the quantiles of the earliest times."""
    reach = total = 0
    unreachable, times = [], []
    for label, s, m in results:
        reach += int(m.reachable.sum())
        total += m.reachable.size
        times += m.first_time[m.reachable].tolist()
        unreachable += [(label, s.targets[t].id, round(float(m.best[t]), 4))
                        for t in np.flatnonzero(~m.reachable)]
    return {'threshold': threshold, 'total': total, 'reachable': reach,
            'fraction': reach / total if total else 1.0,
            'first_time_quantiles_5_50_95_s': [round(float(q), 2) for q in np.quantile(times, [0.05, 0.5, 0.95])] if times else [],
            'unreachable': unreachable}


def suite_ceiling_motion(suite: str, seed: int, budget: float, threshold: float = DONE_CONFIDENCE,
                         indices=None, params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS) -> dict:
    """``ceiling_motion`` of a generated suite (``indices``: a subset of its scenarios): as
    ``ceiling.suite_ceiling``, with the budget and the earliest times' quantiles."""
    if suite not in SIZES:
        raise ValueError(f'suite: {suite!r} is not one of {list(SIZES)}')
    idx = list(range(SIZES[suite])) if indices is None else list(indices)
    rows = []
    for i in idx:
        s = generate(suite, seed, i)
        rows.append((i, s, scenario_ceiling_motion(s, budget, params, threshold)))
    return {'suite': suite, 'seed': seed, 'scenarios': len(idx), 'budget_s': float(budget),
            **summary(rows, threshold)}
