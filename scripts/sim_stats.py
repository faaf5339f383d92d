#!/usr/bin/env python3
"""Start-of-episode difficulty of a scenario suite, as JSON: how many targets in view already
score >= 0.9, the mean initial confidence of detected targets (paper's IAC, eq. 17), the
suite's ceiling (``ptz_lab.ceiling.suite_ceiling``: the share of targets some camera can
bring to >= 0.9 at all, noise-free, targets frozen at start) and its ceiling_motion
(``ptz_lab.ceiling_motion.suite_ceiling_motion``: the share some camera can bring to >= 0.9 at
a frame of their true paths within ``--budget`` s, from the start poses at the head rates; the
bound for moving targets).

    source scripts/env.sh && python scripts/sim_stats.py --suite base --seed 0 [--budget 30]

A target's initial confidence is its best score over the cameras at reset (noisy detector
scores for "detected", noise-free expected scores for "in view")."""
from __future__ import annotations

import argparse
import json

import numpy as np

from ptz_lab.ceiling import suite_ceiling
from ptz_lab.ceiling_motion import suite_ceiling_motion
from ptz_lab.evaluate import EvalConfig
from ptz_sim_node.suites import suite
from ptz_sim_node.world import World


def stats(name: str, seed: int, budget: float | None = EvalConfig.max_episode_time) -> dict:
    """The JSON; ``budget`` None leaves ceiling_motion out (null)."""
    in_view_best, detected_best, per_scenario = [], [], []
    for k, s in enumerate(suite(name, seed)):
        w = World(s, seed=seed * 100003 + k)
        v = w.view()
        inv = v.in_view.any(axis=0)
        in_view_best += list(v.expected.max(axis=0)[inv])
        best = np.zeros(w.num_targets)
        seen = np.zeros(w.num_targets, bool)
        for c in range(w.num_cameras):
            for d in w.detections(c):
                i = w.target_ids.index(d.truth_id)
                best[i] = max(best[i], d.confidence)
                seen[i] = True
        detected_best += list(best[seen])
        if seen.any():
            per_scenario.append(float(best[seen].mean()))
    ib, db = np.asarray(in_view_best), np.asarray(detected_best)
    return {
        'suite': name, 'seed': seed, 'scenarios': len(suite(name, seed)),
        'targets_in_view': int(ib.size),
        'fraction_in_view_already_ge_0.9': float(np.mean(ib >= 0.9)) if ib.size else 0.0,
        'targets_detected': int(db.size),
        'mean_initial_confidence_detected': float(db.mean()) if db.size else 0.0,
        'iac_mean_of_scenario_means': float(np.mean(per_scenario)) if per_scenario else 0.0,
        'iac_std_of_scenario_means': float(np.std(per_scenario)) if per_scenario else 0.0,
        'initial_confidence_quantiles_5_50_95': [float(q) for q in np.quantile(db, [0.05, 0.5, 0.95])] if db.size else [],
        'ceiling': suite_ceiling(name, seed),
        'ceiling_motion': None if budget is None else suite_ceiling_motion(name, seed, budget),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--suite', default='base', choices=['base', 'complex', 'scale'])
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--budget', type=float, default=EvalConfig.max_episode_time,
                    help="s of episode for ceiling_motion (default: evaluate's --max-episode-time)")
    args = ap.parse_args()
    if not (args.budget >= 0 and args.budget < float('inf')):
        ap.error(f'--budget must be a finite number of seconds >= 0 (got {args.budget})')
    print(json.dumps(stats(args.suite, args.seed, args.budget), indent=2))


if __name__ == '__main__':
    main()
