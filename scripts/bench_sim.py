#!/usr/bin/env python3
"""Simulator benchmark, printed as JSON (medians over repeats; the machine is shared, so
compare medians and ratios, not single runs):

    source scripts/env.sh && python scripts/bench_sim.py [--quick]

- batched camera-steps per second (BatchSim.step: velocity commands + advance + a noisy frame
  for every camera of every world) at 3 cameras x 4 targets on the base suite
  (``batched_3x4``) and on the complex suite (``batched_3x4_complex``: moving targets on paths,
  occluders, haze), and at 32 cameras x 64 targets (``batched_32x64``);
- single-env steps per second (SingleCameraEnv.step) on the base (``single_env``) and the
  complex suite (``single_env_complex``);
- render time of one camera view at 640x360 and 1920x1080 (complex suite: occluders, haze).

Targets (issue 9, 2-core machine): batched >= 300,000 camera-steps/s at 3x4 on the base suite
and >= 150,000 on the complex suite, single env on the complex suite >= 3,000 steps/s (issue 3:
single env on the base suite >= 5,000), 640x360 render <= 5 ms."""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from ptz_lab.sim_env import SingleCameraEnv
from ptz_sim_node.batch import BatchSim
from ptz_sim_node.render import render
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World


def _median_rate(fn, count, repeats):
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        n = fn()
        rates.append(n / (time.perf_counter() - t0))
    return statistics.median(rates), rates


def batched(suite_name, indices, worlds, steps, repeats):
    scenarios = [generate(suite_name, 0, indices[i % len(indices)]) for i in range(worlds)]
    sim = BatchSim(scenarios, seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, sim.N, sim.C, 4))
    actions[..., 3] = rng.uniform(0.2, 2.0, (steps, sim.N, sim.C))
    sim.step(actions[0])

    def run():
        for a in actions:
            sim.step(a)
        return steps * sim.N * sim.C
    med, all_rates = _median_rate(run, steps, repeats)
    return {'cameras': sim.C, 'targets': sim.T, 'worlds': sim.N, 'steps_per_repeat': steps,
            'camera_steps_per_s': round(med), 'all_repeats': [round(r) for r in all_rates]}


def single_env(steps, repeats, suite_name='base'):
    env = SingleCameraEnv(suite_name, max_steps=10 ** 9)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 4)).astype(np.float32)
    actions[:, 3] = rng.uniform(0.2, 2.0, steps)

    def run():
        env.reset(seed=0)
        for a in actions:
            env.step(a)
        return steps
    med, all_rates = _median_rate(run, steps, repeats)
    return {'steps_per_s': round(med), 'all_repeats': [round(r) for r in all_rates]}


def render_ms(width, height, frames, repeats):
    w = World(generate('complex', 0, 80), seed=0)
    times = []
    for _ in range(repeats):
        for c in range(w.num_cameras):
            for _ in range(frames):
                t0 = time.perf_counter()
                render(w, c, width, height)
                times.append(time.perf_counter() - t0)
    return {'median_ms': round(1e3 * statistics.median(times), 3),
            'p90_ms': round(1e3 * float(np.quantile(times, 0.9)), 3), 'frames': len(times)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--quick', action='store_true', help='fewer repeats (smoke run)')
    args = ap.parse_args()
    rep = 2 if args.quick else 5
    b34 = batched('base', list(range(100, 150)), 4096, 5 if args.quick else 20, rep)
    b34c = batched('complex', list(range(67, 100)), 4096, 5 if args.quick else 20, rep)
    b3264 = batched('scale', list(range(20, 30)), 16, 3 if args.quick else 10, rep)
    env = single_env(500 if args.quick else 3000, rep)
    envc = single_env(500 if args.quick else 3000, rep, 'complex')
    r640 = render_ms(640, 360, 5 if args.quick else 20, rep)
    r1080 = render_ms(1920, 1080, 3 if args.quick else 10, rep)
    out = {
        'machine': {'cpus': os.cpu_count(), 'python': platform.python_version(), 'numpy': np.__version__},
        'batched_3x4': b34, 'batched_3x4_complex': b34c, 'batched_32x64': b3264,
        'single_env': env, 'single_env_complex': envc,
        'render_640x360': r640, 'render_1920x1080': r1080,
        'targets': {
            'batched_3x4_camera_steps_per_s': {'target': 300000, 'measured': b34['camera_steps_per_s'],
                                               'met': b34['camera_steps_per_s'] >= 300000},
            'batched_3x4_complex_camera_steps_per_s': {
                'target': 150000, 'measured': b34c['camera_steps_per_s'],
                'met': b34c['camera_steps_per_s'] >= 150000},
            'single_env_steps_per_s': {'target': 5000, 'measured': env['steps_per_s'],
                                       'met': env['steps_per_s'] >= 5000},
            'single_env_complex_steps_per_s': {'target': 3000, 'measured': envc['steps_per_s'],
                                               'met': envc['steps_per_s'] >= 3000},
            'render_640x360_ms': {'target': 5.0, 'measured': r640['median_ms'], 'met': r640['median_ms'] <= 5.0},
        },
    }
    print(json.dumps(out, indent=2))


if __name__ == '__main__':
    main()
