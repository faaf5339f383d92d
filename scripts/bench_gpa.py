#!/usr/bin/env python3
"""GPA decision-latency benchmark (issue 10 point 8), printed as JSON:

    source scripts/env.sh && OMP_NUM_THREADS=1 python scripts/bench_gpa.py [--weights gpa.pt]

One decision = everything between the planner input arriving and the assignments being ready:
association of every camera's new frame into the global tracks (``GlobalTracker.update``), the
graph joint state (``build_graph``) and the forward pass with the greedy choice and
``make_assignments`` (``GpaPlanner.decide``). The Hungarian baseline gets the same input in the
same run, with its own tracker (the same work again) and the same ``build_graph`` (it needs the
feasibility mask), then its cost matrix and ``linear_sum_assignment``. One core
(``torch.set_num_threads(1)``; set OMP_NUM_THREADS=1 too); the two planners alternate which
runs first at each decision. Warm-up decisions are excluded.

Scenes (``SyntheticScene``): C poles 150 m apart on the border y = 0 facing +y, T targets on the
ground in front (70 % people at 1.4 m/s, 30 % vehicles at 8 m/s, reflecting at the area's
edges). Each decision 2 s later every camera delivers a fresh frame with a detection (box,
world ray, noisy foot point, L2-normalised 128-d feature as ptz_lea_node.features gives) for
each target in its field of view and detection range (10 % misses); heads pan and zoom between
decisions; cameras the GNN assigned at the previous decision report their LEA busy on it
(half of them) or done. Both planners see the identical inputs.

Also reported: the GNN with ``GraphConfig.cam_target_k = 8`` (``gnn_k8_*``: message edges capped
per camera; its tracker time is the GNN's own update of that decision, the same work); the
median parts of both planners' decisions (``parts_ms``: tracker, graph, forward + choice +
assignments; Hungarian's graph + cost + assignment); mean graph sizes (``graph``); graph build +
forward alone on a dense border (``dense_64x256_ms``: poles 20 m apart, ~7k feasible pairs) with
cam_target_k 0 and 8; the thread CPU time per decision (``*_cpu_p50``: the wall-clock numbers
include waiting for a core on a shared machine, these do not); and the machine. 60 timed decisions per size after 10 warm-up ones, 30 at
64x256 (``latency_ms[...]["decisions"]``), 8 in the dense block. Latency does not depend on the
weights' values: without ``--weights`` the shipped weights are timed, or where none are installed
a freshly initialised GpaNet and the JSON says ``"weights": "random-init"``. The machine may be shared: compare medians of one run.

Targets (issue 10): gnn p50 <= 5 ms at 3x4 and <= 50 ms at 64x256.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass

import numpy as np
import scipy
import torch

from ptz_common import defaults as D
from ptz_common.assignment import AssignmentSet
from ptz_common.detection import Detection
from ptz_common.head import HeadState
from ptz_gpa_node.graph import GraphConfig
from ptz_gpa_node.model import GpaNet
from ptz_gpa_node.observation import (LEA_DONE, LEA_ENHANCING, LEA_IDLE, CameraObservation,
                                      LeaReport, PlannerInput)
from ptz_gpa_node.planner import SHIPPED_WEIGHTS, GpaPlanner, PlannerConfig, load_planner
from ptz_lab.baselines import HungarianPlanner

SIZES = ((3, 4), (8, 16), (32, 64), (64, 256))
FEATURE_DIM = 128               # ptz_lea_node.features.FeatureConfig.dim
IMAGE_W, IMAGE_H = D.IMAGE_SIZE
DEG = math.pi / 180.0


@dataclass(frozen=True)
class SceneConfig:
    spacing: float = 150.0          # m between poles (the scenario suites' layout)
    depth: tuple[float, float] = (15.0, 200.0)   # m, targets' y range in front of the border
    margin: float = 50.0            # m beyond the outer poles
    dt: float = 2.0                 # s between decisions
    vehicle_share: float = 0.3
    person_speed: float = 1.4       # m/s
    vehicle_speed: float = 8.0      # m/s
    # m: detection range at zoom z is this x z (a 1.7 m person is ~6 px tall at 150 m at the
    # wide end of a 640 px, 60 deg image; the image size grows with the zoom).
    detect_range_per_zoom: float = 150.0
    miss_rate: float = 0.1
    bearing_sigma: float = 0.002    # rad, box-centre ray noise
    feature_noise: float = 0.15     # per-sighting appearance noise (cosine ~0.99 to its look)
    busy_share: float = 0.5         # of the cameras assigned last time, still busy on it


class SyntheticScene:
    """A moving synthetic world that yields PlannerInputs, one per decision (see the module
    docstring). ``truth_id`` of every detection is the target's index (for tests only)."""

    def __init__(self, n_cam: int, n_tgt: int, seed: int = 0, cfg: SceneConfig = SceneConfig()):
        self.cfg, self.rng = cfg, np.random.default_rng(seed)
        rng = self.rng
        self.n_cam, self.n_tgt = n_cam, n_tgt
        x0 = -0.5 * cfg.spacing * (n_cam - 1)
        self.mount_x = x0 + cfg.spacing * np.arange(n_cam)
        self.bounds = (x0 - cfg.margin, -x0 + cfg.margin, *cfg.depth)
        self.pan = rng.uniform(-40, 40, n_cam) * DEG
        self.zoom = rng.uniform(1.0, 2.5, n_cam)
        self.vehicle = rng.uniform(size=n_tgt) < cfg.vehicle_share
        self.pos = np.stack([rng.uniform(self.bounds[0], self.bounds[1], n_tgt),
                             rng.uniform(self.bounds[2], self.bounds[3], n_tgt)], -1)
        heading = rng.uniform(-math.pi, math.pi, n_tgt)
        speed = np.where(self.vehicle, cfg.vehicle_speed, cfg.person_speed)
        self.vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], -1)
        looks = rng.standard_normal((n_tgt, FEATURE_DIM))
        self.looks = looks / np.linalg.norm(looks, axis=1, keepdims=True)
        self.stamp = 0.0
        self.steps = 0

    def _move(self) -> None:
        cfg, rng = self.cfg, self.rng
        self.stamp += cfg.dt
        self.pos += self.vel * cfg.dt
        lo, hi = np.array(self.bounds[0::2]), np.array(self.bounds[1::2])
        for k in range(2):              # reflect at the area's edges
            out = (self.pos[:, k] < lo[k]) | (self.pos[:, k] > hi[k])
            self.pos[out, k] = np.clip(self.pos[out, k], lo[k], hi[k])
            self.vel[out, k] *= -1.0
        # The LEAs move the heads between decisions: pans wander about the border's normal
        # (mean-reverting, so the fields of view keep covering the area), zooms about 1.5x.
        self.pan = np.clip(0.7 * self.pan + rng.normal(0, 20 * DEG, self.n_cam),
                           D.PAN_LIMITS[0], D.PAN_LIMITS[1])
        self.zoom = np.clip(np.exp(0.5 * np.log(self.zoom) + rng.normal(0.2, 0.3, self.n_cam)),
                            1.0, 4.0)

    def _head(self, c: int) -> HeadState:
        z = float(self.zoom[c])
        hfov = 2 * math.atan(math.tan(D.HFOV_WIDE / 2) / z)
        vfov = 2 * math.atan(math.tan(hfov / 2) * IMAGE_H / IMAGE_W)
        return HeadState(pan=float(self.pan[c]), tilt=-4 * DEG, zoom=z, hfov=hfov, vfov=vfov,
                         mount_x=float(self.mount_x[c]), mount_y=0.0, mount_yaw=90 * DEG,
                         camera_id=f'cam{c}', stamp=self.stamp)

    def _detections(self, h: HeadState) -> list[Detection]:
        cfg, rng = self.cfg, self.rng
        dx, dy = self.pos[:, 0] - h.mount_x, self.pos[:, 1] - h.mount_y
        r = np.hypot(dx, dy)
        f_px = (IMAGE_W / 2) / math.tan(h.hfov / 2)
        out = []
        for j in np.flatnonzero(r <= cfg.detect_range_per_zoom * h.zoom):
            height_m = 1.5 if self.vehicle[j] else 1.7
            bearing = math.atan2(dy[j], dx[j]) + rng.normal(0, cfg.bearing_sigma)
            rel = math.remainder(bearing - h.yaw, 2 * math.pi)
            centre_el = math.atan2(height_m / 2 - h.mount_z, r[j])
            foot_el = math.atan2(-h.mount_z, r[j])
            if abs(rel) >= h.hfov / 2 or abs(centre_el - h.tilt) >= h.vfov / 2 \
                    or rng.uniform() < cfg.miss_rate:
                continue
            cx = IMAGE_W / 2 + f_px * math.tan(rel)
            cy = IMAGE_H / 2 - f_px * math.tan(centre_el - h.tilt)
            bottom = IMAGE_H / 2 - f_px * math.tan(foot_el - h.tilt)
            box_h = max(2.0, 2 * (bottom - cy))
            box_w = box_h * (2.5 if self.vehicle[j] else 0.4)
            ground = None
            if bottom < IMAGE_H - 1:
                # The foot point: the target's near edge, with range-growing noise.
                sigma = 0.7 + 0.008 * r[j]
                depth = 2.0 if self.vehicle[j] else 0.3
                gx = self.pos[j, 0] - depth * dx[j] / r[j] + rng.normal(0, sigma)
                gy = self.pos[j, 1] - depth * dy[j] / r[j] + rng.normal(0, sigma)
                ground = (float(gx), float(gy), 0.0)
            feat = self.looks[j] + cfg.feature_noise * rng.standard_normal(FEATURE_DIM) \
                / math.sqrt(FEATURE_DIM)
            reach = r[j] / (cfg.detect_range_per_zoom * h.zoom)
            out.append(Detection(
                class_name='vehicle' if self.vehicle[j] else 'person',
                confidence=float(np.clip(0.95 - 0.6 * reach + rng.normal(0, 0.05), 0.05, 0.99)),
                cx=float(cx), cy=float(cy), width=float(box_w), height=float(box_h),
                image_width=IMAGE_W, image_height=IMAGE_H, truth_id=int(j),
                feature=feat / np.linalg.norm(feat), bearing=float(bearing),
                elevation=float(centre_el), ground=ground))
        return out

    def next_input(self, previous: AssignmentSet | None = None) -> PlannerInput:
        """The next decision's input, ``dt`` after the last. ``previous``: the decision taken on
        the last input; its assigned cameras report their LEA busy on it or done."""
        if self.steps:
            self._move()
        self.steps += 1
        prev = {a.camera_id: a for a in previous.assignments} if previous is not None else {}
        cams = []
        for c in range(self.n_cam):
            h = self._head(c)
            a = prev.get(h.camera_id)
            lea = LeaReport(state=LEA_IDLE, stamp=self.stamp)
            if a is not None and not a.idle:
                busy = self.rng.uniform() < self.cfg.busy_share
                lea = LeaReport(state=LEA_ENHANCING if busy else LEA_DONE, target_id=a.target_id,
                                decision_step=self.steps - 1, confidence=0.6,
                                best_confidence=0.7 if busy else 0.92, steps=5, stamp=self.stamp)
            cams.append(CameraObservation(
                camera_id=h.camera_id, head=h, detections=tuple(self._detections(h)),
                detections_stamp=self.stamp - float(self.rng.uniform(0.0, 0.1)), lea=lea))
        return PlannerInput(stamp=self.stamp, cameras=tuple(cams))


class _SameTargets:
    """Stands in for a tracker: hands back the targets another planner's tracker just made, so
    a second graph configuration is timed on exactly the same targets without tracking twice."""

    def __init__(self):
        self.targets = []

    def update(self, inp):
        return self.targets

    def reset(self):
        self.targets = []


def _timed(fn, sink: list):
    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        out = fn(*a, **kw)
        sink.append(time.perf_counter() - t0)
        return out
    return wrapper


def _pct(values, q):
    return float(np.percentile(np.asarray(values) * 1e3, q))


def bench_size(n_cam: int, n_tgt: int, net: GpaNet, decisions: int, warmup: int, seed: int):
    scene = SyntheticScene(n_cam, n_tgt, seed=seed)
    gnn = GpaPlanner(net, PlannerConfig())
    k8 = GpaPlanner(net, PlannerConfig(graph=GraphConfig(cam_target_k=8)))
    same = _SameTargets()
    k8.tracker = same
    hun = HungarianPlanner(PlannerConfig())
    track_t: list[float] = []
    hun_track_t: list[float] = []
    gnn.tracker.update = _timed(gnn.tracker.update, track_t)
    hun.tracker.update = _timed(hun.tracker.update, hun_track_t)
    t = {'gnn': [], 'gnn_k8': [], 'hungarian': [], 'observe': [], 'decide': [], 'gnn_cpu': [],
         'hungarian_cpu': []}
    sizes = {'targets': [], 'feasible_pairs': [], 'edges': [], 'edges_k8': []}
    prev = None
    for k in range(warmup + decisions):
        inp = scene.next_input(prev)

        def run_gnn():
            c0, t0 = time.thread_time(), time.perf_counter()
            g = gnn.observe(inp)
            t1 = time.perf_counter()
            d = gnn.decide(g, k)
            t2, c2 = time.perf_counter(), time.thread_time()
            return d, t1 - t0, t2 - t1, c2 - c0

        def run_hun():
            c0, t0 = time.thread_time(), time.perf_counter()
            dh = hun.decide(hun.observe(inp), k)
            return dh, time.perf_counter() - t0, time.thread_time() - c0

        if k % 2 == 0:
            (d, obs, dec, cg), (dh, th, ch) = run_gnn(), run_hun()
        else:
            (dh, th, ch), (d, obs, dec, cg) = run_hun(), run_gnn()
        same.targets = d.targets
        t0 = time.perf_counter()
        gk = k8.observe(inp)
        k8.decide(gk, k)
        tk = time.perf_counter() - t0 + track_t[-1]
        prev = d.assignments
        if k < warmup:
            continue
        for key, v in (('gnn', obs + dec), ('hungarian', th), ('gnn_k8', tk), ('observe', obs),
                       ('decide', dec), ('gnn_cpu', cg), ('hungarian_cpu', ch)):
            t[key].append(v)
        sizes['targets'].append(len(d.targets))
        sizes['feasible_pairs'].append(int(d.graph.feasible.sum()))
        sizes['edges'].append(int(d.graph.edge_index.shape[1]))
        sizes['edges_k8'].append(int(gk.edge_index.shape[1]))
    tracker = track_t[warmup:]
    latency = {f'{m}_{p}': round(_pct(t[m], q), 3) for m in ('gnn', 'hungarian', 'gnn_k8')
               for p, q in (('p50', 50), ('p95', 95))}
    # CPU time of the deciding thread: what the decision costs without the wait for a core
    # that a shared machine adds to the wall-clock numbers above.
    for m in ('gnn_cpu', 'hungarian_cpu'):
        latency[f'{m}_p50'] = round(_pct(t[m], 50), 3)
    latency['decisions'] = decisions
    parts = {'gnn_tracker': round(_pct(tracker, 50), 3),
             'gnn_graph': round(_pct(np.subtract(t['observe'], tracker), 50), 3),
             'gnn_forward_choice_assignments': round(_pct(t['decide'], 50), 3),
             'hungarian_tracker': round(_pct(hun_track_t[warmup:], 50), 3),
             'hungarian_graph_cost_assignment': round(
                 _pct(np.subtract(t['hungarian'], hun_track_t[warmup:]), 50), 3)}
    graph = {key: round(statistics.mean(v), 1) for key, v in sizes.items()}
    return latency, parts, graph


def bench_dense(net: GpaNet, decisions: int, warmup: int, seed: int, n_cam: int = 64,
                n_tgt: int = 256):
    """Graph build + forward only (one untimed tracker feeds both) on a dense border: poles
    20 m apart, so most targets are within max_range of half the cameras and CAM_TARGET edges
    dominate; with cam_target_k 0 (every feasible pair) and 8."""
    scene = SyntheticScene(n_cam, n_tgt, seed=seed, cfg=SceneConfig(spacing=20.0, margin=150.0))
    tracker = GpaPlanner(net).tracker
    same = _SameTargets()
    planners = {k: GpaPlanner(net, PlannerConfig(graph=GraphConfig(cam_target_k=k)))
                for k in (0, 8)}
    for p in planners.values():
        p.tracker = same
    t = {k: [] for k in planners}
    edges = {k: [] for k in planners}
    prev = None
    for step in range(warmup + decisions):
        inp = scene.next_input(prev)
        same.targets = tracker.update(inp)
        for k, p in planners.items():
            t0 = time.perf_counter()
            g = p.observe(inp)
            d = p.decide(g, step)
            if step >= warmup:
                t[k].append(time.perf_counter() - t0)
                edges[k].append(int(g.edge_index.shape[1]))
        prev = d.assignments
    out = {'decisions': decisions, 'targets': len(same.targets),
           'feasible_pairs': int(g.feasible.sum())}
    for k in planners:
        out[f'k{k}_graph_forward_p50'] = round(_pct(t[k], 50), 3)
        out[f'k{k}_graph_forward_p95'] = round(_pct(t[k], 95), 3)
        out[f'k{k}_edges'] = round(statistics.mean(edges[k]), 1)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--weights', help='gpa.pt to time (default: the shipped weights if installed, '
                    'else a fresh GpaNet, seed 0)')
    ap.add_argument('--decisions', type=int, default=60, help='timed decisions per size')
    # The tracker takes most of a second per decision at 64x256 on a loaded 2-core machine
    # (twice: GNN and Hungarian), so fewer decisions there keep the whole run near 2 minutes.
    ap.add_argument('--decisions-large', type=int, default=30,
                    help='timed decisions at 64x256 and larger (0: same as --decisions)')
    ap.add_argument('--warmup', type=int, default=10,
                    help='untimed decisions first (the tracker fills up over ~20 s of scene)')
    ap.add_argument('--dense-decisions', type=int, default=8,
                    help='decisions of the dense 64x256 graph+forward block (0: skip)')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--sizes', default=','.join(f'{c}x{t}' for c, t in SIZES),
                    help='comma-separated CxT list')
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    if not args.weights and SHIPPED_WEIGHTS.is_file():
        args.weights = str(SHIPPED_WEIGHTS)
    if args.weights:
        net, weights = load_planner(args.weights).net, args.weights
    else:
        torch.manual_seed(args.seed)
        net, weights = GpaNet(PlannerConfig().net_config()), 'random-init'
    net.eval()
    out = {'latency_ms': {}, 'parts_ms': {}, 'graph': {}, 'weights': weights}
    t_start = time.perf_counter()
    for spec in args.sizes.split(','):
        c, tg = (int(v) for v in spec.lower().split('x'))
        n = args.decisions_large if (args.decisions_large and c * tg >= 64 * 256) else args.decisions
        lat, parts, graph = bench_size(c, tg, net, n, args.warmup, args.seed)
        key = f'{c}x{tg}'
        out['latency_ms'][key], out['parts_ms'][key], out['graph'][key] = lat, parts, graph
        print(f'{key}: {lat}', file=sys.stderr)
    if args.dense_decisions > 0:
        out['dense_64x256_ms'] = bench_dense(net, args.dense_decisions, 3, args.seed)
        print(f"dense 64x256: {out['dense_64x256_ms']}", file=sys.stderr)
    out['targets'] = {'gnn_p50_3x4_ms': 5.0, 'gnn_p50_64x256_ms': 50.0}
    out['machine'] = {
        'cpus': os.cpu_count(), 'torch_threads': torch.get_num_threads(),
        'omp_num_threads': os.environ.get('OMP_NUM_THREADS'),
        'load_average': [round(v, 2) for v in os.getloadavg()],
        'torch': torch.__version__, 'numpy': np.__version__, 'scipy': scipy.__version__,
        'python': platform.python_version(), 'processor': platform.processor() or platform.machine(),
    }
    out['wall_s'] = round(time.perf_counter() - t_start, 1)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
