"""How well the planner's tracker associates, scored against the simulator's truth with
motmetrics (IDF1, MOTA, id switches, precision, recall), ROS-free.

Detections are made the way the LEA makes them (``ptz_lab.lea_on_world.frame_detections``:
the simulator's modelled detector, world rays from the head state, appearance features from
the rendered frame), every camera's frame at the same instant, one tracker update per
``period``. The cameras scan: each pans back and forth around its start pan at ``scan_rate``,
so targets leave a view and come back (the tracker must keep or recover their ids), and
blurred frames of a moving head are part of the input. The complex suite adds moving targets
on paths with turns and stops (the CV model's test), occluders and haze.

**Truth is used here only, for scoring**: the tracker never sees it (``truth_id`` rides on the
detections because the simulator's detector sets it, and the tracker does not read it).
Per decision the ground truth is the set of targets some camera detected in this decision's
frames, at their true positions (``World.truth()``); the hypotheses are the tracks sighted in
this decision that have a ground position. A target no camera detects is not scored (no
association could find it), nor is a coasting track (it is a memory, not a claim that the
target is there now). A track matches a target within ``match_distance`` m (default 3 m: half
the simulator's minimum start spacing of 6 m between targets, so a matched track is about that
target and not its neighbour, and above the foot point's typical error at 100-200 m).

Beside the MOT metrics, ``assignment_errors``: what an assignment built from a matched track
(``ptz_gpa_node.assignments.aim_from`` and the distance and velocity ``make_assignments`` sends)
gets wrong for each camera that does not see the target then (the out-of-view case an LEA is
sent on): bearing and elevation against the true box centre from that camera's optical centre,
ln of the distance against the true one, and the track's velocity against the true one, with
the track's age (s since a camera last saw it). ``lea_cases`` draws its out-of-view
assignments with these errors.
Distance matrices are built here (motmetrics' ``distances`` helpers call ``np.asfarray``,
which numpy 2 removed).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Sequence

import motmetrics as mm
import numpy as np
from ptz_common.command import HeadCommand
from ptz_common.angles import bearing_to_point, wrap
from ptz_gpa_node.assignments import aim_from
from ptz_gpa_node.observation import CameraObservation, PlannerInput
from ptz_gpa_node.tracks import GlobalTracker, TrackerConfig
from ptz_lea_node.features import FeatureExtractor
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.world import World

from .lea_on_world import frame_detections

DEG = math.pi / 180.0
METRICS = ('idf1', 'idp', 'idr', 'mota', 'motp', 'num_switches', 'precision', 'recall',
           'num_false_positives', 'num_misses', 'num_objects', 'num_frames',
           'num_unique_objects', 'mostly_tracked', 'num_fragmentations')


@dataclass(frozen=True)
class EvalConfig:
    duration: float = 60.0          # s of simulated time per scenario
    period: float = 0.5             # s between tracker updates (planner decisions)
    scan: bool = True               # cameras pan back and forth (False: they keep the start pose)
    scan_rate: float = 3.0 * DEG    # rad/s, slow enough for the detector to keep up (blur)
    scan_amplitude: float = 30.0 * DEG   # rad either side of the start pan
    match_distance: float = 3.0     # m, see the module docstring
    tracker: TrackerConfig = field(default_factory=TrackerConfig)


def scenario_indices(suite: str, count: int) -> list[int]:
    """``count`` indices spread evenly over the suite, so every target count (2/3/4) is in."""
    n = SIZES[suite]
    if not 1 <= count <= n:
        raise ValueError(f'scenarios: {count} not in 1..{n} for suite {suite!r}')
    return sorted({int(i * n / count) for i in range(count)})


class _Scanner:
    """Pans every head between start pan +- amplitude, reversing at the ends."""

    def __init__(self, world: World, cfg: EvalConfig):
        self.cfg = cfg
        self.lo, self.hi, self.sign = [], [], []
        for c, spec in enumerate(world.scenario.cameras):
            self.lo.append(max(spec.pan_limits[0], spec.pan - cfg.scan_amplitude))
            self.hi.append(min(spec.pan_limits[1], spec.pan + cfg.scan_amplitude))
            self.sign.append(1.0 if c % 2 == 0 else -1.0)   # neighbours sweep opposite ways

    def command(self, world: World) -> None:
        for c in range(world.num_cameras):
            pan = world.head_state(c).pan
            if pan >= self.hi[c]:
                self.sign[c] = -1.0
            elif pan <= self.lo[c]:
                self.sign[c] = 1.0
            world.command(c, HeadCommand.velocity(pan_rate=self.sign[c] * self.cfg.scan_rate,
                                                  duration=self.cfg.period + 0.05))


def planner_input(world: World, features: FeatureExtractor | None) -> PlannerInput:
    """What gpa_node would hear now: every camera's head state and this frame's detections."""
    cams = tuple(CameraObservation(camera_id=cid, head=world.head_state(c),
                                   detections=tuple(frame_detections(world, c, features)),
                                   detections_stamp=world.time)
                 for c, cid in enumerate(world.camera_ids))
    return PlannerInput(stamp=world.time, cameras=cams)


ERROR_KEYS = ('bearing', 'elevation', 'log_distance', 'velocity_x', 'velocity_y', 'age')


def assignment_errors(world: World, inp: PlannerInput, track, tid: int,
                      visible: np.ndarray) -> list[tuple]:
    """(bearing, elevation, ln distance, vx, vy error, age) of the assignment ``track`` gives
    each camera that does not see target ``tid`` now (``visible``: ``World.visible_matrix()``;
    truth: scoring only)."""
    out = []
    i = world.target_ids.index(tid)
    centre = world.target_center(tid)
    for c, cam in enumerate(inp.cameras):
        if visible[c, i]:
            continue
        b, e = aim_from(cam, track)
        h = cam.head
        tb, te = bearing_to_point((h.mount_x, h.mount_y, h.mount_z), tuple(centre))
        d = math.hypot(track.position[0] - h.mount_x, track.position[1] - h.mount_y)
        td = math.hypot(centre[0] - h.mount_x, centre[1] - h.mount_y)
        vx, vy = world.vel[i]
        out.append((wrap(b - tb), e - te, math.log(max(d, 1e-3) / max(td, 1e-3)),
                    track.velocity[0] - vx, track.velocity[1] - vy, inp.stamp - track.last_seen))
    return out


def summarise_errors(rows: list[tuple]) -> dict:
    """Mean, std and the 50th / 90th percentiles of |error| per key (angles in degrees)."""
    if not rows:
        return {'count': 0}
    a = np.asarray(rows, dtype=np.float64)
    out = {'count': int(len(a))}
    for k, key in enumerate(ERROR_KEYS):
        x = a[:, k] / DEG if key in ('bearing', 'elevation') else a[:, k]
        name = key + ('_deg' if key in ('bearing', 'elevation') else '')
        out[name] = {'mean': round(float(x.mean()), 4), 'std': round(float(x.std()), 4),
                     'abs_p50': round(float(np.percentile(np.abs(x), 50)), 4),
                     'abs_p90': round(float(np.percentile(np.abs(x), 90)), 4)}
    return out


def run_scenario(scenario: Scenario, seed: int, cfg: EvalConfig,
                 features: FeatureExtractor | None) -> tuple[mm.MOTAccumulator, dict]:
    """One scenario: the accumulator of every decision, and counts of tracks and targets (and
    the assignment errors of the matched tracks, ``errors``)."""
    world = World(scenario, seed=seed)
    tracker = GlobalTracker(cfg.tracker)
    scanner = _Scanner(world, cfg) if cfg.scan else None
    acc = mm.MOTAccumulator(auto_id=True)
    ids_seen, targets_seen, errors = set(), set(), []
    steps = int(round(cfg.duration / cfg.period))
    for _ in range(steps + 1):
        inp = planner_input(world, features)
        targets = tracker.update(inp)
        # Scoring only from here: the truth ids of what was detected, the truth positions.
        truth = {t.id: t.position for t in world.truth().targets}
        gt = sorted({d.truth_id for c in inp.cameras for d in c.detections})
        hyp = [t for t in targets if t.sightings and t.position_known]
        dist = np.full((len(gt), len(hyp)), np.nan)
        for i, tid in enumerate(gt):
            for j, h in enumerate(hyp):
                d = math.hypot(truth[tid][0] - h.position[0], truth[tid][1] - h.position[1])
                if d <= cfg.match_distance:
                    dist[i, j] = d
        acc.update(gt, [h.id for h in hyp], dist)
        visible = world.visible_matrix()
        for i, tid in enumerate(gt):
            if np.isfinite(dist[i]).any():
                errors += assignment_errors(world, inp, hyp[int(np.nanargmin(dist[i]))], tid, visible)
        ids_seen.update(t.id for t in targets)
        targets_seen.update(gt)
        if scanner is not None:
            scanner.command(world)
        world.advance(cfg.period)
    return acc, {'tracks_started': len(ids_seen), 'targets_detected': len(targets_seen),
                 'errors': errors}


def evaluate(suite: str, seeds: int | Sequence[int], count: int, cfg: EvalConfig = EvalConfig()) -> dict:
    """Metrics of ``count`` scenarios of ``suite`` drawn with each of ``seeds``: overall (all
    seeds' decisions pooled), per seed and per scenario, as plain JSON-ready numbers."""
    seeds = [seeds] if isinstance(seeds, int) else list(seeds)
    features = FeatureExtractor()
    accs, names, extra, by_seed, errors = [], [], {}, {}, []
    start = time.perf_counter()
    for seed in seeds:
        for index in scenario_indices(suite, count):
            scenario = generate(suite, seed, index)
            acc, counts = run_scenario(scenario, seed * 100003 + index, cfg, features)
            errors += counts.pop('errors')
            accs.append(acc)
            names.append(scenario.name)
            extra[scenario.name] = counts
            by_seed.setdefault(seed, []).append(len(accs) - 1)
    mh = mm.metrics.create()
    summary = mh.compute_many(accs, metrics=list(METRICS), names=names, generate_overall=True)
    rows = {name: _row(summary.loc[name]) for name in summary.index}
    overall = _with_counts(rows.pop('OVERALL'), [extra[n] for n in names])
    for name, counts in extra.items():
        rows[name].update(counts)
    per_seed = {}
    if len(seeds) > 1:
        for seed, idx in by_seed.items():
            sub = mh.compute_many([accs[i] for i in idx], metrics=list(METRICS),
                                  names=[names[i] for i in idx], generate_overall=True)
            per_seed[str(seed)] = _with_counts(_row(sub.loc['OVERALL']), [extra[names[i]] for i in idx])
    return {'suite': suite, 'seeds': seeds, 'scenarios': names, 'overall': overall,
            'assignment_errors': summarise_errors(errors), 'error_rows': errors,
            'per_seed': per_seed, 'per_scenario': rows,
            'wall_s': round(time.perf_counter() - start, 2)}


def _with_counts(row: dict, counts: list[dict]) -> dict:
    row['tracks_started'] = sum(c['tracks_started'] for c in counts)
    row['targets_detected'] = sum(c['targets_detected'] for c in counts)
    return row


def _row(series) -> dict:
    out = {}
    for k in METRICS:
        v = float(series[k])
        out[k] = int(v) if k.startswith('num_') or k == 'mostly_tracked' else \
            (round(v, 4) if math.isfinite(v) else None)
    return out


def config_dict(cfg: EvalConfig) -> dict:
    """The configuration as JSON-ready numbers (angles in degrees)."""
    d = asdict(cfg)
    d['scan_rate_deg_s'] = round(d.pop('scan_rate') / DEG, 6)
    d['scan_amplitude_deg'] = round(d.pop('scan_amplitude') / DEG, 6)
    return d
