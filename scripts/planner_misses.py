#!/usr/bin/env python3
"""Where a planner's misses are, against the truth oracle's: per target the planner did not
enhance, was it ever tracked (a track of the planner's matched to it, ``TrackOracle.match``),
and did the oracle enhance it? Prints JSON.

    source scripts/env.sh && python scripts/planner_misses.py [--suite complex] [--seed 50]
        [--counts 3,4] [--per-count 33] [--method hungarian] [--jobs 2]

A target the planner never tracked can only be found by looking where no detection points
(search); one it tracked but did not enhance is what a better assignment could still win. The
oracle (``ptz_lab.oracle``, simulator truth) chooses among all true targets, found or not. The
episodes are evaluate's: the suite's scenes from ``--seed`` (validation is 50; never pass the
test seed 0 to tune on), world seed = suite index, 10 planner steps, 30 s, the shipped LEA.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ptz_lab.baselines import PLANNERS, make_planner
from ptz_lab.evaluate import select
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lab.oracle import OraclePlanner
from ptz_lab.track_oracle import TrackOracle
from ptz_lea_node.config import LeaNodeConfig
from ptz_sim_node.suites import SIZES, generate


def play(job) -> tuple[list[bool], list[bool]]:
    """(tracked, enhanced) per target of one episode; ``job`` = (method, suite, seed, index)."""
    method, suite, seed, index = job
    scene = generate(suite, seed, index)
    env = OptionEnv(OptionEnvConfig(suite=suite, end_when='all_enhanced', max_steps=10,
                                    max_episode_time=30.0, lea=LeaNodeConfig(standalone=False)))
    truth = method == 'oracle'
    planner = OraclePlanner(env) if truth else make_planner(method)
    matcher = TrackOracle(env)
    obs, _ = env.reset(seed=index, options={'scenario': scene, 'world_seed': index})
    planner.reset()
    tracked = np.zeros(len(scene.targets), dtype=bool)
    graph, done, step = planner.observe(obs), False, 0
    while True:
        if not truth and planner._targets:
            j = matcher.match(planner._inp, planner._targets)
            tracked[j[j >= 0]] = True
        if done:
            break
        step += 1
        obs, _, terminated, truncated, _ = env.step(planner.decide(graph, step).assignments)
        graph, done = planner.observe(obs), terminated or truncated
    return tracked.tolist(), env.world.enhanced().tolist()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--suite', default='complex', choices=[s for s in SIZES if s != 'dispatch'])
    ap.add_argument('--seed', type=int, default=50)
    ap.add_argument('--counts', default='3,4', help='target counts, comma-separated')
    ap.add_argument('--per-count', type=int, default=33)
    ap.add_argument('--method', default='hungarian', choices=[p for p in PLANNERS if p != 'gnn'])
    ap.add_argument('--jobs', type=int, default=2)
    a = ap.parse_args(argv)
    try:
        counts = [int(c) for c in a.counts.split(',') if c.strip()]
    except ValueError:
        ap.error(f'--counts: {a.counts!r} is not a comma-separated list of integers')
    if a.seed < 0 or a.per_count < 1 or a.jobs < 1:
        ap.error('--seed must be >= 0, --per-count and --jobs >= 1')
    groups = select([generate(a.suite, a.seed, i) for i in range(SIZES[a.suite])], a.per_count)
    missing = [c for c in counts if c not in groups]
    if missing:
        ap.error(f'--counts: the {a.suite} suite has no scenes with {missing} targets '
                 f'(it has {sorted(groups)})')
    index = [i for c in counts for i, _ in groups[c]]
    with ProcessPoolExecutor(a.jobs, mp_context=mp.get_context('fork')) as pool:
        mine = list(pool.map(play, [(a.method, a.suite, a.seed, i) for i in index]))
        best = list(pool.map(play, [('oracle', a.suite, a.seed, i) for i in index]))
    tracked = np.concatenate([m[0] for m in mine]).astype(bool)
    enhanced = np.concatenate([m[1] for m in mine]).astype(bool)
    oracle = np.concatenate([b[1] for b in best]).astype(bool)
    out = {'suite': a.suite, 'seed': a.seed, 'counts': counts, 'scenes': len(index),
           'method': a.method, 'targets': int(tracked.size),
           'enhanced': int(enhanced.sum()), 'oracle_enhanced': int(oracle.sum()),
           'missed_never_tracked': int((~tracked & ~enhanced).sum()),
           'missed_never_tracked_oracle_enhanced': int((~tracked & ~enhanced & oracle).sum()),
           'missed_tracked': int((tracked & ~enhanced).sum()),
           'missed_tracked_oracle_enhanced': int((tracked & ~enhanced & oracle).sum()),
           'enhanced_oracle_not': int((enhanced & ~oracle).sum()),
           'command': 'planner_misses.py ' + ' '.join(sys.argv[1:] if argv is None else argv)}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
