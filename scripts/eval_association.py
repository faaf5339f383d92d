#!/usr/bin/env python3
"""The Global Planner's target association against simulator truth, as JSON on stdout: IDF1,
MOTA, id switches, precision and recall (motmetrics) per suite: overall, per seed, per scenario
(``ptz_lab.association_eval``; truth is used for scoring only).

    source scripts/env.sh && OMP_NUM_THREADS=1 python scripts/eval_association.py \\
        --suite base,complex --seed 0,1,2 --scenarios 20 --duration 60 \\
        > src/ptz_gpa_node/doc/association.json

Scanning cameras by default (``--static`` keeps every head at its start pose).
``--errors-out F`` also writes the assignment errors themselves (up to ``--error-rows`` per
suite, drawn evenly), the pool ``lea_cases`` draws its out-of-view assignments from:

    ... --errors-out src/ptz_lab/ptz_lab/suites/assignment_errors.json"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from ptz_lab.association_eval import ERROR_KEYS, EvalConfig, config_dict, evaluate
from ptz_sim_node.suites import SIZES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--suite', default='base,complex',
                   help=f'comma-separated suites out of {",".join(SIZES)} (default base,complex)')
    p.add_argument('--seed', default='0',
                   help='suite seed, or comma-separated seeds pooled per suite (default 0)')
    p.add_argument('--scenarios', type=int, default=20,
                   help='scenarios per suite, spread evenly over it (default 20)')
    p.add_argument('--duration', type=float, default=60.0, help='simulated s per scenario (default 60)')
    p.add_argument('--period', type=float, default=0.5, help='s between tracker updates (default 0.5)')
    p.add_argument('--static', action='store_true', help='cameras keep their start pose (no scan)')
    p.add_argument('--errors-out', default='', help='also write the assignment error rows here (JSON)')
    p.add_argument('--error-rows', type=int, default=4000, help='most error rows per suite (default 4000)')
    a = p.parse_args(argv)
    suites = [s for s in a.suite.split(',') if s]
    bad = [s for s in suites if s not in SIZES]
    if bad or not suites:
        p.error(f'--suite: {bad or a.suite!r} not in {list(SIZES)}')
    if a.duration <= 0 or a.period <= 0:
        p.error('--duration and --period must be > 0')
    try:
        seeds = [int(x) for x in a.seed.split(',') if x]
    except ValueError:
        p.error(f'--seed: {a.seed!r} is not a comma-separated list of integers')
    if not seeds or min(seeds) < 0:
        p.error('--seed: give one or more seeds >= 0')
    cfg = dataclasses.replace(EvalConfig(), duration=a.duration, period=a.period, scan=not a.static)
    out = {'command': 'python scripts/eval_association.py ' + ' '.join(sys.argv[1:] if argv is None else argv),
           'config': config_dict(cfg), 'suites': {}}
    pools = {}
    for s in suites:
        try:
            out['suites'][s] = evaluate(s, seeds, a.scenarios, cfg)
        except ValueError as e:
            p.error(str(e))
        rows = out['suites'][s].pop('error_rows')
        keep = sorted({int(i * len(rows) / a.error_rows) for i in range(a.error_rows)}) \
            if len(rows) > a.error_rows else range(len(rows))
        pools[s] = [[round(v, 6) for v in rows[i]] for i in keep]
    if a.errors_out:
        with open(a.errors_out, 'w') as f:
            json.dump({'command': out['command'], 'columns': list(ERROR_KEYS),
                       'units': 'rad, rad, ln(m/m), m/s, m/s, s',
                       'suites': pools}, f, separators=(',', ':'))
            f.write('\n')
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write('\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
