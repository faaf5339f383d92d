#!/usr/bin/env python3
"""A first look at the planners side by side on the option-level env (issue 11's `evaluate`
will replace it with the paper's full metrics and tables). Prints JSON.

    source scripts/env.sh && OMP_NUM_THREADS=1 python scripts/compare_planners.py \
        --suite base --episodes 30 --methods gnn,untrained,hungarian,greedy,static \
        [--weights W1.pt,W2.pt,W3.pt]

Scenarios: suite seed 0 (never trained on: training draws seed 100, validation seed 50),
``episodes`` of them spread evenly over the suite (2, 3 and 4 targets on base), each with the
noise stream seed = its number. Episodes end as in training (mean confidence >= 0.8 on two
consecutive planner steps, or 10 steps). Per method: VERA at the episode's end (the one success
rule, observed), ACR (the mean over planner steps of the share of targets some camera detects),
planner steps, and VERA per target count; beside them the ceiling of the same scenarios. ``gnn`` runs once per weights file; ``untrained`` is the
same network freshly initialised (torch seed 0): what training adds over the architecture and
the choice mask alone.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from ptz_gpa_node.baselines import make_planner
from ptz_gpa_node.episode import play
from ptz_gpa_node.option_env import OptionEnv, OptionEnvConfig
from ptz_gpa_node.planner import SHIPPED_WEIGHTS, GpaPlanner
from ptz_sim_node.ceiling import suite_ceiling
from ptz_sim_node.suites import SIZES


def run(planner, env: OptionEnv, suite: str, episodes: int) -> dict:
    vera, acr, steps, by_t = [], [], [], {}
    t0 = time.perf_counter()
    for k in range(episodes):
        played = play(planner, env, seed=k, options={'scenario': (k * SIZES[suite]) // episodes})
        info = played[-1][2]
        by_t.setdefault(len(info['target_ids']), []).append(info['vera'])
        vera.append(info['vera'])
        acr.append(float(np.mean([i['coverage'] for _, _, i in played])))
        steps.append(len(played))
    return {'VERA': round(float(np.mean(vera)), 4), 'ACR': round(float(np.mean(acr)), 4),
            'steps': round(float(np.mean(steps)), 2),
            'VERA_by_targets': {str(t): round(float(np.mean(v)), 4) for t, v in sorted(by_t.items())},
            'episodes': episodes, 'wall_s': round(time.perf_counter() - t0, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--suite', default='base', choices=['base', 'complex'])
    ap.add_argument('--episodes', type=int, default=30)
    ap.add_argument('--methods', default='gnn,hungarian,greedy,static')
    ap.add_argument('--weights', default=str(SHIPPED_WEIGHTS),
                    help='comma-separated gpa.pt files for gnn (default: the shipped one)')
    a = ap.parse_args(argv)
    if not 0 < a.episodes <= SIZES[a.suite]:
        ap.error(f'--episodes must be 1..{SIZES[a.suite]} for the {a.suite} suite')
    torch.set_num_threads(1)
    env = OptionEnv(OptionEnvConfig(suite=a.suite, suite_seed=0))
    # The ceiling of exactly these scenarios: the share of their targets some camera can bring
    # to >= 0.9 at all (noise-free, frozen at the start): no method can enhance more.
    ceil = suite_ceiling(a.suite, 0, indices=[(k * SIZES[a.suite]) // a.episodes
                                              for k in range(a.episodes)])
    out = {'suite': a.suite, 'suite_seed': 0,
           'ceiling': {k: ceil[k] for k in ('fraction', 'reachable', 'total')}, 'results': {}}
    for m in a.methods.split(','):
        if m == 'gnn':
            for w in a.weights.split(','):
                if not Path(w).is_file():
                    ap.error(f'no weights file {w}')
                out['results'][f'gnn:{Path(w).name}'] = run(make_planner('gnn', w), env, a.suite, a.episodes)
        elif m == 'untrained':
            torch.manual_seed(0)
            out['results'][m] = run(GpaPlanner(), env, a.suite, a.episodes)
        else:
            try:
                planner = make_planner(m)
            except ValueError as exc:
                ap.error(str(exc))
            out['results'][m] = run(planner, env, a.suite, a.episodes)
        print(f'{m} done', file=sys.stderr)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
