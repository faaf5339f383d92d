"""The tracker's outputs stay those of the implementation the GPA network was trained on.

``data/tracker_reference.npz`` holds what ``GlobalTracker`` reported, decision by decision, on
recorded input sequences when it was written (commit 5cdbbe3; tracks.py and association.py as
of 04ea9e0, one filterpy filter per track and one Python call per pair; written again with that
tracker when the simulator moved to its frame clock and common random numbers): simulator runs
(association_eval's way: base, complex and scale suite scenarios, scanning cameras, rendered
features) and scripts/bench_gpa.py's synthetic scenes at 8x16 and 32x64 (stand-in decisions
bring LEA busy / done reports), two of them with ground-less detections, feature-less
detections and repeated frames, so that the bearing association, position-unknown tracks and
the repeated-frame path are in. Any change to the tracker or its association must reproduce
it: the same track ids, classes, flags and sightings exactly, positions, velocities,
confidences and the fused feature to 1e-9. The vectorised filter is also checked against
filterpy's ``KalmanFilter`` directly.

The inputs are generated again here (seeded) rather than stored, which keeps the fixture small;
a signature of each decision's input is stored with the outputs so that a change of the
simulator or of the bench scene is reported as such and not as a tracker difference.

Regenerate only with a tracker whose outputs are the trained-on ones (tracks.py and
association.py of 04ea9e0 put back in place first):

    python tests/gpa/test_tracker_speed_equivalence.py --write
"""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from ptz_common.assignment import Assignment, AssignmentSet
from ptz_gpa_node.observation import PlannerInput
from ptz_gpa_node.tracks import GlobalTracker

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = Path(__file__).resolve().parent / 'data' / 'tracker_reference.npz'
ATOL = 1e-9
CLASSES = ('person', 'vehicle')

# name -> how its inputs are made. Simulator: (suite, scenario index, seconds at 0.5 s per
# decision); the indices cover 2-4 targets, a re-identification (complex 33) and tracks dropped
# after max_coast (complex 66, 99); scale 0 has 8 cameras and 16 targets. Bench scenes:
# (cameras, targets, decisions, variant).
SEQUENCES = {
    'sim-base-0': ('sim', 'base', 0, 30.0),
    'sim-base-50': ('sim', 'base', 50, 30.0),
    'sim-base-100': ('sim', 'base', 100, 30.0),
    'sim-complex-33': ('sim', 'complex', 33, 45.0),
    'sim-complex-66': ('sim', 'complex', 66, 45.0),
    'sim-complex-99': ('sim', 'complex', 99, 45.0),
    'sim-scale-0': ('sim', 'scale', 0, 20.0),
    'bench-8x16': ('bench', 8, 16, 30, 'plain'),
    'bench-8x16-degraded': ('bench', 8, 16, 40, 'degraded'),
    'bench-32x64': ('bench', 32, 64, 20, 'plain'),
    'bench-32x64-degraded': ('bench', 32, 64, 16, 'degraded'),
}


def _bench_module():
    # The same module object test_baselines loads (dataclasses look their module up).
    if 'bench_gpa' not in sys.modules:
        spec = importlib.util.spec_from_file_location('bench_gpa', ROOT / 'scripts' / 'bench_gpa.py')
        mod = importlib.util.module_from_spec(spec)
        sys.modules['bench_gpa'] = mod
        spec.loader.exec_module(mod)
    return sys.modules['bench_gpa']


def _sim_run(suite: str, index: int, duration: float, tracker: GlobalTracker):
    from ptz_lab.association_eval import EvalConfig, _Scanner, planner_input
    from ptz_lea_node.features import FeatureExtractor
    from ptz_sim_node.suites import generate
    from ptz_sim_node.world import World

    cfg = EvalConfig(duration=duration)
    world = World(generate(suite, 0, index), seed=index)   # evaluate()'s seed for seed 0
    scanner = _Scanner(world, cfg)
    features = FeatureExtractor()
    for _ in range(int(round(duration / cfg.period)) + 1):
        inp = planner_input(world, features)
        yield inp, tracker.update(inp)
        scanner.command(world)
        world.advance(cfg.period)


def _degrade(inp: PlannerInput, k: int, last: dict) -> PlannerInput:
    """Every 4th detection loses its foot point (box cut by the border), every 7th its feature;
    every 3rd decision the odd cameras hand over their previous frame again (gpa_node gives
    every decision the latest messages, so an old frame comes twice)."""
    cams = []
    for c, cam in enumerate(inp.cameras):
        if k % 3 == 2 and c % 2 == 1 and cam.camera_id in last:
            cam = last[cam.camera_id]
        else:
            dets = tuple(d.with_(ground=None if (i + k + c) % 4 == 0 else d.ground,
                                 feature=None if (i + 2 * k + c) % 7 == 0 else d.feature)
                         for i, d in enumerate(cam.detections))
            cam = type(cam)(camera_id=cam.camera_id, head=cam.head, detections=dets,
                            detections_stamp=cam.detections_stamp, lea=cam.lea)
        last[cam.camera_id] = cam
        cams.append(cam)
    return PlannerInput(stamp=inp.stamp, cameras=tuple(cams))


def _bench_run(n_cam: int, n_tgt: int, decisions: int, variant: str, tracker: GlobalTracker):
    scene = _bench_module().SyntheticScene(n_cam, n_tgt, seed=0)
    prev, last = None, {}
    for k in range(decisions):
        inp = scene.next_input(prev)
        if variant == 'degraded':
            inp = _degrade(inp, k, last)
        targets = tracker.update(inp)
        yield inp, targets
        # Stand-in decisions (no planner: the reference must not depend on the GNN): two of
        # three cameras take a reported target, so LEA busy / done reports come back.
        ids = [t.id for t in targets]
        prev = AssignmentSet(decision_step=k, assignments=tuple(
            Assignment(camera_id=cam.camera_id, target_id=ids[(3 * c + k) % len(ids)])
            for c, cam in enumerate(inp.cameras) if ids and (c + k) % 3 != 0))


def _projection(dim: int) -> np.ndarray:
    return np.random.default_rng(12345).standard_normal((dim, 2))


def record(name: str) -> dict[str, np.ndarray]:
    """Run sequence ``name`` through a fresh tracker: its outputs and its inputs' signature as
    flat arrays."""
    spec = SEQUENCES[name]
    tracker = GlobalTracker()
    run = _sim_run(*spec[1:], tracker) if spec[0] == 'sim' else _bench_run(*spec[1:], tracker)
    ints, floats, sight_ints, sight_floats, signature = [], [], [], [], []
    for k, (inp, targets) in enumerate(run):
        cam_index = {c: i for i, c in enumerate(inp.camera_ids)}
        dets = [d for c in inp.cameras for d in c.detections]
        feats = [np.asarray(d.feature, dtype=float) for d in dets if d.feature is not None]
        proj = _projection(len(feats[0])) if feats else None
        signature.append([inp.stamp, len(dets), sum(c.detections_stamp for c in inp.cameras),
                          sum(d.bearing for d in dets),
                          sum(d.ground[0] + d.ground[1] for d in dets if d.ground is not None),
                          float(np.sum(np.array(feats) @ proj)) if feats else 0.0])
        for t in targets:
            f = (np.asarray(t.feature) @ _projection(len(t.feature))) if t.feature is not None \
                else (math.nan, math.nan)
            ints.append([k, t.id, CLASSES.index(t.class_name), t.position_known, t.enhanced,
                         t.feature is not None, len(t.sightings)])
            floats.append([*t.position, *t.velocity, t.initial_confidence, t.best_confidence,
                           t.last_seen, *f])
            for s in t.sightings:
                # The bearing names the detection (box-centre ray with noise); the rest of a
                # sighting is copied from the same detection.
                sight_ints.append([k, t.id, cam_index[s.camera_id]])
                sight_floats.append([s.bearing, s.confidence])
    return {'ints': np.array(ints, dtype=np.int32).reshape(-1, 7),
            'floats': np.array(floats, dtype=np.float64).reshape(-1, 9),
            'sight_ints': np.array(sight_ints, dtype=np.int32).reshape(-1, 3),
            'sight_floats': np.array(sight_floats, dtype=np.float64).reshape(-1, 2),
            'signature': np.array(signature, dtype=np.float64)}


@pytest.fixture(scope='module')
def reference():
    with np.load(FIXTURE) as data:
        return {key: data[key] for key in data.files}


def _first_decision(a: np.ndarray, b: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray) -> int:
    """Decision of the first row where two tables part (for the failure message)."""
    n = min(len(a), len(b))
    bad = np.flatnonzero(np.any(~np.isclose(a[:n], b[:n], atol=ATOL, rtol=0.0, equal_nan=True)
                                if a.dtype.kind == 'f' else a[:n] != b[:n], axis=1))
    row = int(bad[0]) if bad.size else n
    return int(rows_a[row, 0] if row < len(rows_a) else rows_b[min(row, len(rows_b) - 1), 0])


@pytest.mark.parametrize('name', list(SEQUENCES))
def test_tracker_outputs_match_the_reference(name, reference):
    got = record(name)
    want = {key: reference[f'{name}/{key}'] for key in got}
    sig_ok = got['signature'].shape == want['signature'].shape and np.allclose(
        got['signature'], want['signature'], atol=ATOL, rtol=1e-12)
    for key, rows in (('ints', 'ints'), ('floats', 'ints'), ('sight_ints', 'sight_ints'),
                      ('sight_floats', 'sight_ints')):
        a, b = got[key], want[key]
        same = a.shape == b.shape and (np.array_equal(a, b) if a.dtype.kind == 'i' else
                                       np.allclose(a, b, atol=ATOL, rtol=0.0, equal_nan=True))
        if not same:
            where = _first_decision(a, b, got[rows], want[rows])
            hint = '' if sig_ok else (' -- but the inputs differ from the recorded ones too '
                                      '(simulator or bench scene changed?)')
            pytest.fail(f'{name}: {key} differ from the reference from decision {where}{hint}')
    # The tracker's outputs feed the next inputs (bench LEA reports), so the inputs are checked
    # last: equal outputs on changed inputs would be a fixture that no longer tests anything.
    assert sig_ok, f'{name}: the inputs are not the recorded ones (simulator or bench scene changed)'


def test_the_reference_covers_the_paths_that_matter(reference):
    # Not a tracker check: the fixture itself must exercise what the vectorised code replaced.
    ints = np.concatenate([reference[f'{n}/ints'] for n in SEQUENCES])
    # Rows (target x decision) as recorded: 130, 130, 2089, 2081, 338.
    assert (ints[:, 3] == 0).sum() > 100           # position-unknown tracks reported
    assert (ints[:, 5] == 0).sum() > 100           # tracks without a feature
    assert ints[:, 4].sum() > 1000                 # enhanced through LEA reports
    assert (ints[:, 6] == 0).sum() > 1000          # coasting (predicted, unseen)
    assert (ints[:, 6] > 1).sum() > 200            # fused from several cameras in one decision
    assert max(len(np.unique(reference[f'{n}/ints'][:, 1])) for n in SEQUENCES) > 60


def test_the_vectorised_filter_is_filterpys():
    # The tracker's CV filter (all tracks at once) against filterpy's KalmanFilter, one filter
    # per track, over 60 steps: gaps of 0-3 s (0 = not due, left as it is) and measurements on
    # about half the tracks per step, chained (no re-synchronisation).
    from filterpy.common import Q_discrete_white_noise
    from filterpy.kalman import KalmanFilter
    from ptz_gpa_node.tracks import cv_predict, cv_update

    rng = np.random.default_rng(1)
    k, H = 8, np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    var = rng.choice([1.5 ** 2, 5.0 ** 2], k)
    kfs = []
    for _ in range(k):
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.x = np.array([rng.uniform(-3000, 3000), rng.uniform(0, 300), 0.0, 0.0])
        s = rng.uniform(0.7, 3.0)
        kf.P = np.diag([s * s, s * s, 25.0, 25.0])
        kfs.append(kf)
    x = np.array([kf.x for kf in kfs]).T.copy()
    P = np.moveaxis(np.array([kf.P for kf in kfs]), 0, -1).copy()
    for _ in range(60):
        dt = rng.uniform(0.0, 3.0, k) * (rng.uniform(size=k) < 0.8)
        for kf, step, v in zip(kfs, dt, var):
            if step > 0:
                F = np.eye(4)
                F[0, 2] = F[1, 3] = step
                kf.predict(F=F, Q=Q_discrete_white_noise(dim=2, dt=step, var=v, block_size=2,
                                                         order_by_dim=False))
        cv_predict(x, P, dt, var)
        seen = np.flatnonzero(rng.uniform(size=k) < 0.5)
        z = np.array([kfs[i].x[:2] + rng.normal(0.0, 3.0, 2) for i in seen]).T.reshape(2, -1)
        r = rng.uniform(0.7, 3.0, seen.size) ** 2
        for c, i in enumerate(seen):
            kfs[i].update(z[:, c], R=np.eye(2) * r[c], H=H)
        if seen.size:
            x[:, seen], P[:, :, seen] = cv_update(x[:, seen], P[:, :, seen], z, r)
        for i, kf in enumerate(kfs):
            # Measured: ~1e-15 of the largest entry (BLAS sums in another order).
            assert np.max(np.abs(x[:, i] - kf.x)) <= 1e-12 * np.max(np.abs(kf.x))
            assert np.max(np.abs(P[:, :, i] - kf.P)) <= 1e-12 * np.max(np.abs(kf.P))


def write_fixture() -> None:
    out = {}
    for name in SEQUENCES:
        for key, value in record(name).items():
            out[f'{name}/{key}'] = value
        print(name, {k: v.shape for k, v in out.items() if k.startswith(name + '/')}, flush=True)
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(FIXTURE, **out)
    print(FIXTURE, FIXTURE.stat().st_size, 'bytes')


if __name__ == '__main__':
    if sys.argv[1:] != ['--write']:
        sys.exit(__doc__)
    write_fixture()
