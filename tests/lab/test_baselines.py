"""The hand-made planners (baselines.py): Hungarian optimality and doubling-up, greedy nearest,
the feasibility mask, busy LEAs locked, truth-id blindness of every planner (the GNN too), the
factory, and a smoke run of scripts/bench_gpa.py's scene builder and JSON (no timing)."""
from __future__ import annotations

import dataclasses
import importlib.util
import io
import json
import math
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
import torch

from ptz_common.detection import Detection
from ptz_common.head import HeadState
from ptz_gpa_node.model import NO_TARGET, GpaNet
from ptz_gpa_node.observation import (LEA_DONE, LEA_ENHANCING, CameraObservation, GlobalTarget,
                                      LeaReport, PlannerInput)
from ptz_gpa_node.decoding import optimal_choice
from ptz_gpa_node.planner import GpaPlanner, save_planner
from ptz_gpa_node.tracks import GlobalTracker
from ptz_lab.baselines import (PLANNERS, GreedyPlanner, HungarianKfPlanner, HungarianPlanner,
                               RandomPlanner,
                               StaticPlanner, hungarian_costs, make_planner,
                               untrained_planner)

ROOT = Path(__file__).resolve().parents[2]
DIM = 16
DEG = math.pi / 180.0


def _bench():
    if 'bench_gpa' in sys.modules:
        return sys.modules['bench_gpa']
    spec = importlib.util.spec_from_file_location('bench_gpa', ROOT / 'scripts' / 'bench_gpa.py')
    mod = importlib.util.module_from_spec(spec)
    sys.modules['bench_gpa'] = mod          # dataclasses look their module up while defined
    spec.loader.exec_module(mod)
    return mod


def head(i: int, x: float, **kw) -> HeadState:
    pose = dict(mount_x=x, mount_y=0.0, mount_yaw=90 * DEG, tilt=-3 * DEG, camera_id=f'cam{i}')
    pose.update(kw)
    return HeadState(**pose)


def det(h: HeadState, xy, look: int, conf: float = 0.5) -> Detection:
    """A person standing at ``xy`` as ``h`` sees it (ray, foot point, a unit feature of its look)."""
    dx, dy = xy[0] - h.mount_x, xy[1] - h.mount_y
    f = np.zeros(DIM)
    f[look] = 1.0
    return Detection(class_name='person', confidence=conf, cx=320.0, cy=180.0, width=8.0,
                     height=20.0, image_width=640, image_height=360, feature=f,
                     bearing=math.atan2(dy, dx), elevation=-math.atan2(h.mount_z, math.hypot(dx, dy)),
                     ground=(float(xy[0]), float(xy[1]), 0.0))


def scene(heads, points, seen_by=None, leas=None, stamp: float = 1.0) -> PlannerInput:
    """Targets at ``points`` (look k = index k); each seen by the cameras in seen_by[k] (default:
    camera 0, in point order, so the tracker numbers them 0, 1, ...)."""
    seen_by = seen_by or [(0,)] * len(points)
    leas = leas or {}
    cams = []
    for c, h in enumerate(heads):
        dets = tuple(det(h, p, k) for k, p in enumerate(points) if c in seen_by[k])
        cams.append(CameraObservation(h.camera_id, h, detections=dets, detections_stamp=stamp,
                                      lea=leas.get(c, LeaReport())))
    return PlannerInput(stamp, tuple(cams))


def decide(planner, inp, step: int = 1):
    return planner.decide(planner.observe(inp), step)


def chosen(decision) -> dict[str, int]:
    return {a.camera_id: a.target_id for a in decision.assignments.assignments}


# ---------------------------------------------------------------------- Hungarian


def test_hungarian_planner_covers_every_target_and_doubles_up():
    heads = [head(i, x) for i, x in enumerate((-150.0, 0.0, 150.0))]
    inp = scene(heads, [(-140.0, 60.0), (140.0, 60.0)], seen_by=[(0,), (2,)])
    d = decide(HungarianPlanner(), inp)
    got = chosen(d)
    assert set(got.values()) == {0, 1}                   # both targets, nobody idle
    assert got['cam0'] == 0 and got['cam2'] == 1         # each by the camera next to it


def test_hungarian_enhances_the_others_first():
    # Two cameras, three targets; target 0 is reported enhanced (an LEA finished it): the two
    # cameras go to the other two, and target 0 waits.
    heads = [head(0, -50.0), head(1, 50.0)]
    points = [(-45.0, 40.0), (0.0, 120.0), (45.0, 200.0)]
    planner = HungarianPlanner()
    first = decide(planner, scene(heads, points, leas={}), step=1)
    assert len(first.targets) == 3
    done = {0: LeaReport(state=LEA_DONE, target_id=0, best_confidence=0.95)}
    second = decide(planner, scene(heads, points, leas=done, stamp=2.0), step=2)
    assert sorted(chosen(second).values()) == [1, 2]


def test_hungarian_costs_follow_the_documented_terms():
    heads = [head(0, 0.0, pan=0.0)]
    inp = scene(heads, [(0.0, 50.0), (50.0, 50.0), (0.0, 300.0)])
    targets = GlobalTracker().update(inp)
    cost = hungarian_costs(inp, targets, np.ones((1, 3), dtype=bool))[0]
    assert cost[0] < cost[1]          # straight ahead is cheaper than a 45 deg pan (4.5 s)
    assert cost[0] < cost[2]          # nearer is cheaper (zoom travel, range)
    assert hungarian_costs(inp, targets, np.zeros((1, 3), dtype=bool))[0].min() >= 1e9


def test_hungarian_kf_costs_each_pair_where_its_slew_would_meet_the_target():
    """A car 80 m ahead of a camera looking 60 deg to its right drives away from it at 12 m/s;
    a walker stands a little further round. Now the car is the nearer slew, but by the time the
    head got there it would have gone 50 deg further: Hungarian takes the car, the Kalman
    scheduler the walker. A static target costs the same either way."""
    h = head(0, 0.0, pan=-60 * DEG)                       # looking at bearing 30 deg
    inp = scene([h], [])
    car = GlobalTarget(id=0, class_name='vehicle', position_known=True, position=(0.0, 80.0),
                       velocity=(-12.0, 0.0))
    walker = GlobalTarget(id=1, class_name='person', position_known=True, position=(-40.0, 80.0))
    targets = [car, walker]
    mask = np.ones((1, 2), dtype=bool)
    now = hungarian_costs(inp, targets, mask)[0]
    lead = hungarian_costs(inp, targets, mask, lead=True)[0]
    assert now[0] < now[1] and lead[0] > lead[1]
    assert lead[1] == pytest.approx(now[1])
    free = np.ones(1, dtype=bool)
    assert optimal_choice(now[None], mask, free).tolist() == [0]
    assert optimal_choice(lead[None], mask, free).tolist() == [1]
    assert HungarianKfPlanner.lead and not HungarianPlanner.lead


# ---------------------------------------------------------------------- greedy, static


def test_greedy_takes_the_nearest_unclaimed_then_doubles_up():
    heads = [head(0, 0.0), head(1, 100.0), head(2, 300.0)]
    # A is nearest to both cam0 (50 m) and cam1 (67 m); B is far from both.
    points = [(40.0, 30.0), (0.0, 200.0)]
    got = chosen(decide(GreedyPlanner(), scene(heads, points)))
    assert got['cam0'] == 0            # its nearest
    assert got['cam1'] == 1            # A is claimed: its nearest unclaimed
    assert got['cam2'] == 0            # all claimed: its nearest (A 261 m, B 316 m)


def test_static_never_sends_a_camera():
    heads = [head(0, 0.0), head(1, 100.0)]
    d = decide(StaticPlanner(), scene(heads, [(10.0, 50.0)]))
    assert all(a.idle for a in d.assignments.assignments) and d.choice.tolist() == [NO_TARGET] * 2
    assert len(d.targets) == 1         # the tracker still runs


# ---------------------------------------------------------------------- shared rules


@pytest.mark.parametrize('cls', [HungarianPlanner, GreedyPlanner, RandomPlanner])
def test_infeasible_targets_are_never_chosen(cls):
    # cam0 can pan only +-30 deg about +y: the target to its side (nearest, cheapest to reach
    # for an unlimited head) is infeasible; cam1 is far beyond max_range of the near target.
    heads = [head(0, 0.0, pan_min=-30 * DEG, pan_max=30 * DEG), head(1, 2000.0)]
    points = [(40.0, 10.0), (0.0, 150.0)]
    d = decide(cls(), scene(heads, points))
    mask = d.graph.mask_matrix().numpy()
    assert not mask[0, 0] and mask[0, 1] and not mask[1].any()
    assert chosen(d) == {'cam0': 1, 'cam1': NO_TARGET}


@pytest.mark.parametrize('cls', [HungarianPlanner, HungarianKfPlanner, GreedyPlanner, RandomPlanner,
                                 StaticPlanner])
def test_infeasible_never_chosen_on_synthetic_scenes(cls):
    bench = _bench()
    sc = bench.SyntheticScene(8, 16, seed=2)
    planner, prev = cls(), None
    for step in range(8):
        d = decide(planner, sc.next_input(prev), step)
        mask = d.graph.mask_matrix().numpy()
        for c, k in enumerate(d.choice.tolist()):
            assert k == NO_TARGET or mask[c, k]
        prev = d.assignments


@pytest.mark.parametrize('cls', [HungarianPlanner, GreedyPlanner, RandomPlanner, StaticPlanner])
def test_busy_leas_keep_their_tasks(cls):
    heads = [head(0, 0.0), head(1, 100.0)]
    points = [(5.0, 40.0), (95.0, 40.0)]
    planner = cls()
    decide(planner, scene(heads, points))
    # cam0 is busy on target 1 (far from it); cam1 is free.
    busy = {0: LeaReport(state=LEA_ENHANCING, target_id=1, decision_step=1)}
    d = decide(planner, scene(heads, points, leas=busy, stamp=2.0), step=2)
    a0 = d.assignments.assignments[0]
    assert a0.target_id == 1 and a0.locked
    assert d.choice[0].item() == NO_TARGET                # not the planner's choice
    if cls is GreedyPlanner:
        assert chosen(d)['cam1'] == 0                     # target 1 counts as claimed


def test_random_draws_every_feasible_assignment_and_repeats_after_reset():
    bench = _bench()
    sc = bench.SyntheticScene(4, 6, seed=3)
    inputs, prev = [], None
    for step in range(6):
        inputs.append(sc.next_input(prev))
        prev = decide(HungarianPlanner(), inputs[-1], step).assignments
    planner = RandomPlanner(seed=7)
    runs = []
    for _ in range(2):
        planner.reset()
        runs.append([decide(planner, inp, step).choice.tolist() for step, inp in enumerate(inputs)])
    assert runs[0] == runs[1]                       # reset restarts the draws
    other = RandomPlanner(seed=8)
    assert [decide(other, inp, step).choice.tolist() for step, inp in enumerate(inputs)] != runs[0]
    # Over many draws on one input, a free camera takes each of its feasible targets.
    d = decide(HungarianPlanner(), inputs[0], 0)
    mask = d.graph.mask_matrix().numpy()
    seen = [set() for _ in range(mask.shape[0])]
    for k in range(200):
        p = RandomPlanner(seed=k)
        for c, t in enumerate(decide(p, inputs[0], 0).choice.tolist()):
            seen[c].add(t)
    for c in range(mask.shape[0]):
        assert seen[c] == set(np.flatnonzero(mask[c]).tolist()) or not mask[c].any()


def test_untrained_is_a_fresh_init_of_the_trained_architecture(tmp_path):
    torch.manual_seed(1)
    save_planner(tmp_path / 'gpa.pt', GpaPlanner())
    trained = make_planner('gnn', tmp_path / 'gpa.pt')
    a, b = untrained_planner(tmp_path / 'gpa.pt', 5), untrained_planner(tmp_path / 'gpa.pt', 5)
    c = untrained_planner(tmp_path / 'gpa.pt', 6)
    pa, pb, pc, pt = (list(x.net.parameters()) for x in (a, b, c, trained))
    assert [p.shape for p in pa] == [p.shape for p in pt]
    assert all(torch.equal(x, y) for x, y in zip(pa, pb))          # seeded
    assert not all(torch.equal(x, y) for x, y in zip(pa, pc))
    assert not all(torch.equal(x, y) for x, y in zip(pa, pt))      # not the trained weights


def _assignment_key(a):
    out = []
    for f in dataclasses.fields(a):
        v = getattr(a, f.name)
        out.append(np.asarray(v).tobytes() if isinstance(v, np.ndarray) else v)
    return tuple('nan' if isinstance(v, float) and math.isnan(v) else v for v in out)


def test_scrambling_truth_ids_changes_no_planner_assignment():
    bench = _bench()
    sc = bench.SyntheticScene(8, 16, seed=5)
    inputs, prev, ref = [], None, HungarianPlanner()
    for step in range(8):
        inp = sc.next_input(prev)
        inputs.append(inp)
        prev = decide(ref, inp, step).assignments
    rng = np.random.default_rng(0)
    scrambled = [dataclasses.replace(inp, cameras=tuple(
        dataclasses.replace(c, detections=tuple(d.with_(truth_id=int(rng.integers(1000)))
                                                for d in c.detections))
        for c in inp.cameras)) for inp in inputs]
    assert any(d.truth_id != e.truth_id for a, b in zip(inputs, scrambled)
               for c, s in zip(a.cameras, b.cameras) for d, e in zip(c.detections, s.detections))
    torch.manual_seed(0)
    net = GpaNet().eval()
    for name in PLANNERS:
        plain, mixed = (make_planner(name, net if name == 'gnn' else None) for _ in range(2))
        for step, (a, b) in enumerate(zip(inputs, scrambled)):
            da, db = decide(plain, a, step), decide(mixed, b, step)
            assert [_assignment_key(x) for x in da.assignments.assignments] == \
                [_assignment_key(x) for x in db.assignments.assignments], (name, step)


def test_make_planner(tmp_path):
    for name in ('hungarian', 'hungarian_kf', 'greedy', 'random', 'static'):
        assert make_planner(name).name == name
    with pytest.raises(ValueError, match='unknown planner'):
        make_planner('lea_only')
    with pytest.raises(ValueError, match='needs weights'):
        make_planner('gnn')
    with pytest.raises(ValueError, match='takes no weights'):
        make_planner('greedy', 'gpa.pt')
    torch.manual_seed(1)
    saved = GpaPlanner()
    save_planner(tmp_path / 'gpa.pt', saved)
    loaded = make_planner('gnn', tmp_path / 'gpa.pt')
    assert isinstance(loaded, GpaPlanner)
    for p, q in zip(saved.net.parameters(), loaded.net.parameters()):
        assert torch.equal(p, q)


# ---------------------------------------------------------------------- bench smoke test


def test_bench_scene_builder_and_json_at_3x4():
    bench = _bench()
    sc = bench.SyntheticScene(3, 4, seed=0)
    tracker, prev, last = GlobalTracker(), None, -math.inf
    n_dets = 0
    for step in range(6):
        inp = sc.next_input(prev)
        assert inp.stamp > last and len(inp.cameras) == 3
        last = inp.stamp
        for c in inp.cameras:
            assert c.detections_stamp <= inp.stamp
            for d in c.detections:
                assert d.feature.shape == (bench.FEATURE_DIM,)
                assert np.isclose(np.linalg.norm(d.feature), 1.0)
                assert d.has_ray and 0 <= d.truth_id < 4
                n_dets += 1
        tracker.update(inp)             # the tracker accepts it (input_check)
        prev = decide(GreedyPlanner(), inp, step).assignments
    assert n_dets > 0
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        assert bench.main(['--sizes', '3x4', '--decisions', '2', '--warmup', '1',
                           '--dense-decisions', '0']) == 0
    result = json.loads(out.getvalue())
    lat = result['latency_ms']['3x4']
    assert {'gnn_p50', 'gnn_p95', 'hungarian_p50', 'hungarian_p95'} <= set(lat)
    from ptz_gpa_node.planner import SHIPPED_WEIGHTS
    assert result['weights'] == (str(SHIPPED_WEIGHTS) if SHIPPED_WEIGHTS.is_file() else 'random-init')
    assert {'cpus', 'torch'} <= set(result['machine'])
