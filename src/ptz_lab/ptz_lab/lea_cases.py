"""Seeded single-camera LEA cases drawn from the simulator's suites (base or complex).

A case is one camera of a base-suite scenario (the other cameras removed, every target kept, so
other targets in view are distractors) and one focus target the LEA is assigned:

- ``in_view``: the focus starts in the camera's wide view with a noise-free confidence in
  [min_confidence, success_threshold) - "a target starts in view below 0.9";
- ``out_of_view``: the focus is outside the starting view (typically a neighbour camera's
  target, the paper's figures 10-11), within ``max_distance`` and the pan limits; the LEA gets
  its bearing and distance as the GPA would send them.

An ``in_view`` assignment's bearing/elevation are the true ones plus Gaussian noise
(``bearing_noise``), with the true distance. An ``out_of_view`` one is what the planner would
really send (``CaseConfig.errors = 'measured'``): the true bearing, elevation, distance and
ground velocity with one row of errors drawn from the fused tracker's, as measured against truth
by ``scripts/eval_association.py --errors-out`` (``suites/assignment_errors.json``, the suite's
own pool: cameras that do not see the target, tracks matched to it), so the LEA also leads the
target's motion with the velocity error a planner's track has. ``errors = 'gaussian'`` gives
out-of-view cases the in-view noise and no velocity instead (the cases of earlier tables). Its appearance feature is what the GPA would
hold: the feature of the target's crop in the rendered starting view of a camera of the full
scenario that sees it (this camera for in_view, a neighbour for out_of_view; none if no camera
sees it). Cases are drawn in a fixed order from
(seed, suite index, camera), so case k of a seed never changes; training uses other seeds
than evaluation.
"""
from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.world import World

KINDS = ('in_view', 'out_of_view')
SUITES = ('base', 'complex')
TRAINING_SEEDS = range(100, 1000)   # suite seeds training may use, and nothing else does
VALIDATION_SEED = 50                # the checkpoint-selection cases of training


def check_evaluation_seed(seed: int) -> None:
    """Refuse case seeds whose scenarios training sees or that chose the checkpoint."""
    if seed < 0:
        raise ValueError(f'case seed must be >= 0, got {seed}')
    if seed in TRAINING_SEEDS or seed % 1000 == VALIDATION_SEED:
        raise ValueError(f'case seed {seed} is not unseen: training uses suite seeds '
                         f'{TRAINING_SEEDS.start}..{TRAINING_SEEDS.stop - 1} and seed '
                         f'{VALIDATION_SEED} selects its checkpoint')


def check_training_seeds(seeds) -> None:
    bad = [s for s in seeds if s not in TRAINING_SEEDS]
    if bad or not seeds:
        raise ValueError(f'training suite seeds must lie in {TRAINING_SEEDS.start}..'
                         f'{TRAINING_SEEDS.stop - 1} (evaluation and validation use the others); '
                         f'got {list(seeds)}')


@dataclass(frozen=True)
class LeaCase:
    kind: str
    scenario: Scenario          # single camera (index 0)
    target_id: int
    bearing: float              # rad, as assigned (true + noise)
    elevation: float            # rad
    distance: float             # m, camera to target, as assigned
    start_expected: float       # noise-free confidence at reset (0 out of view)
    world_seed: int             # noise stream of the episode
    source: str                 # which suite scenario / camera it came from
    feature: np.ndarray | None = None   # the assignment's appearance feature
    velocity: tuple[float, float] = (0.0, 0.0)   # m/s, the assignment's ground velocity


@dataclass(frozen=True)
class CaseConfig:
    min_confidence: float = 0.25     # the sim's detection threshold: below it the target is unseen
    success_threshold: float = 0.9
    max_distance: float = 250.0      # m, out_of_view targets further than this are not assigned
    bearing_noise: float = math.radians(1.0)    # rad, std of the assigned bearing's error
    elevation_noise: float = math.radians(0.3)  # rad
    suite: str = 'base'
    features: bool = True            # give assignments an appearance feature (rendered crop)
    errors: str = 'measured'         # out_of_view assignment errors: 'measured' | 'gaussian'

    def validate(self) -> None:
        if self.errors not in ERROR_MODELS:
            raise ValueError(f'case errors {self.errors!r} are not one of {ERROR_MODELS}')


ERROR_MODELS = ('measured', 'gaussian')
ERRORS_FILE = Path(__file__).resolve().parent / 'suites' / 'assignment_errors.json'


@functools.lru_cache(maxsize=None)
def error_pool(suite: str) -> np.ndarray:
    """(rows, 6) measured assignment errors of ``suite``: bearing, elevation (rad), ln distance,
    velocity x, y (m/s), age (s) (``association_eval.ERROR_KEYS``)."""
    with open(ERRORS_FILE) as f:
        blob = json.load(f)
    rows = blob['suites'].get(suite)
    if not rows:
        raise ValueError(f'{ERRORS_FILE} has no assignment errors of suite {suite!r}')
    return np.asarray(rows, dtype=np.float64)


def single_camera(scenario: Scenario, cam: int) -> Scenario:
    return dataclasses.replace(scenario, cameras=(scenario.cameras[cam],),
                               name=f'{scenario.name}-{scenario.cameras[cam].id}')


def make_cases(kind: str, count: int, seed: int, cfg: CaseConfig = CaseConfig()) -> list[LeaCase]:
    """``count`` cases of ``kind`` from suite seed ``seed`` (and the following seeds if one suite
    has too few eligible targets)."""
    if kind not in KINDS:
        raise ValueError(f'case kind {kind!r} is not one of {KINDS}')
    if cfg.suite not in SUITES:
        raise ValueError(f'case suite {cfg.suite!r} is not one of {SUITES}')
    if count < 1:
        raise ValueError(f'case count must be >= 1, got {count}')
    cfg.validate()
    out: list[LeaCase] = []
    suite_seed = seed
    while len(out) < count:
        rng = np.random.default_rng([seed, suite_seed, 7 + KINDS.index(kind)])
        for index in range(SIZES[cfg.suite]):
            full = generate(cfg.suite, suite_seed, index)
            for cam in range(len(full.cameras)):
                case = _draw(kind, full, cam, rng, cfg, f'{full.name}/{full.cameras[cam].id}')
                if case is not None:
                    out.append(case)
                    if len(out) == count:
                        return out
        suite_seed += 1000
    return out


def _draw(kind, full: Scenario, cam: int, rng, cfg: CaseConfig, source: str) -> LeaCase | None:
    sc = single_camera(full, cam)
    world_seed = int(rng.integers(2 ** 31))
    world = World(sc, seed=world_seed)
    expected = world.expected_confidence(0)
    in_view = world.view().in_view[0]
    spec = sc.cameras[0]
    eligible = []
    for i, t in enumerate(sc.targets):
        if kind == 'in_view':
            ok = in_view[i] and cfg.min_confidence <= expected[i] < cfg.success_threshold
        else:
            b, _ = world.bearing_to(0, world.target_center(t.id))
            pan = math.remainder(b - spec.mount_yaw, 2 * math.pi)
            dist = float(np.linalg.norm(world.target_center(t.id) - world.cam.position[0]))
            ok = (not in_view[i] and dist <= cfg.max_distance
                  and spec.pan_limits[0] <= pan <= spec.pan_limits[1])
        if ok:
            eligible.append(i)
    # Draw the noise whether or not the camera has a case, so later cases do not shift.
    pick = int(rng.integers(1 << 30))
    nb, ne = rng.standard_normal(2)
    measured = kind == 'out_of_view' and cfg.errors == 'measured'
    row = int(rng.integers(1 << 30)) if measured else 0
    if not eligible:
        return None
    i = eligible[pick % len(eligible)]
    tid = sc.targets[i].id
    b, e = world.bearing_to(0, world.target_center(tid))
    dist = float(np.linalg.norm(world.target_center(tid) - world.cam.position[0]))
    feature = assignment_feature(full, cam if kind == 'in_view' else None, tid, world_seed) \
        if cfg.features else None
    if measured:
        pool = error_pool(cfg.suite)
        eb, ee, ed, evx, evy, _ = pool[row % len(pool)]
        vx, vy = world.vel[i]
        return LeaCase(kind=kind, scenario=sc, target_id=tid, bearing=b + eb, elevation=e + ee,
                       distance=dist * math.exp(ed), start_expected=float(expected[i]),
                       world_seed=world_seed, source=source, feature=feature,
                       velocity=(float(vx + evx), float(vy + evy)))
    return LeaCase(kind=kind, scenario=sc, target_id=tid, bearing=b + cfg.bearing_noise * nb,
                   elevation=e + cfg.elevation_noise * ne, distance=dist,
                   start_expected=float(expected[i]), world_seed=world_seed, source=source,
                   feature=feature)


def assignment_feature(full: Scenario, cam: int | None, target_id: int, seed: int):
    """Feature of the target's box in the starting view of camera ``cam`` of the full scenario
    (None: the first camera that detects it), or None when no camera sees it."""
    from ptz_lea_node.features import FeatureExtractor
    world = World(full, seed=seed)
    cams = [cam] if cam is not None else range(len(full.cameras))
    for c in cams:
        if not any(d.truth_id == target_id for d in world.detections(c)):
            continue
        return target_feature(world, c, target_id, FeatureExtractor())
    return None


def target_feature(world: World, cam: int, target_id: int, extractor, image=None):
    """The appearance feature a planner holds for a target: its crop in camera ``cam``'s
    rendered frame, at the box the target projects to (simulator truth: this builds the
    *assignment*, the planner's input, never an LEA decision). None when it is not in view.
    ``image``: the frame (HxWx3 BGR at the camera's image size) if already rendered."""
    i = world.target_ids.index(target_id)
    v = world.view()
    if not bool(v.in_view[cam, i]):
        return None
    iw, ih = world.image_sizes[cam]
    sx, sy = iw / float(world.cam.sensor_w[cam]), ih / float(world.cam.sensor_h[cam])
    box = (float(v.u0[cam, i]) * sx, float(v.v0[cam, i]) * sy,
           float(v.u1[cam, i]) * sx, float(v.v1[cam, i]) * sy)
    if image is None:
        from ptz_sim_node.render import render
        image = np.ascontiguousarray(render(world, cam, iw, ih)[:, :, ::-1])  # RGB -> BGR
    return extractor.extract(image, box)
