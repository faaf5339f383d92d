#!/usr/bin/env python3
"""Write the evaluation's shipped suite files: every scenario of the base, complex and scale
suites at suite seed 0 (never trained on: training draws seed 100, validation seed 50), as one
gzipped multi-document YAML per suite, src/ptz_lab/ptz_lab/suites/<suite>.yaml.gz.

    source scripts/env.sh && python scripts/make_eval_suites.py [--suites dispatch] [--jobs 2]

With ``--seed S --out DIR`` it writes another seed's suite to DIR/<suite>_s<S>.yaml.gz instead
(e.g. a training or validation seed's scenes, to keep or to look at: dispatch scenes take
seconds each to generate).

`evaluate` without --seed reads these files, so a table can be reproduced even after the
generator changes; tests/lab/test_evaluate.py checks that they still equal the generator's
output.
"""
from __future__ import annotations

import argparse
import functools
import gzip
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

from ptz_sim_node.scenario import scenario_to_dict
from ptz_sim_node.suites import SIZES, generate

OUT = Path(__file__).resolve().parent.parent / 'src' / 'ptz_lab' / 'ptz_lab' / 'suites'
SEED = 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description='write the shipped suite files (suite seed 0)')
    ap.add_argument('--suites', default=','.join(SIZES),
                    help='comma-separated, from: ' + ','.join(SIZES) + ' (default: all)')
    ap.add_argument('--jobs', type=int, default=1,
                    help='processes generating the scenarios (the same files whatever the count)')
    ap.add_argument('--seed', type=int, default=SEED,
                    help=f'suite seed (default {SEED}, the shipped evaluation files)')
    ap.add_argument('--out', type=Path, default=None,
                    help='write DIR/<suite>_s<seed>.yaml.gz here instead of the shipped files')
    a = ap.parse_args(argv)
    if a.seed < 0:
        ap.error(f'--seed must be >= 0, got {a.seed}')
    if a.seed != SEED and a.out is None:
        ap.error('--seed other than 0 needs --out (the shipped files are suite seed 0)')
    if a.jobs < 1:
        ap.error(f'--jobs must be >= 1, got {a.jobs}')
    wanted = [x.strip() for x in a.suites.split(',') if x.strip()]
    unknown = [x for x in wanted if x not in SIZES]
    if unknown or not wanted:
        ap.error(f'--suites: {unknown or "(none)"} not among {",".join(SIZES)}')
    out = OUT if a.out is None else a.out
    out.mkdir(parents=True, exist_ok=True)
    if a.jobs == 1:
        for suite in wanted:
            write(suite, map, a.seed, out)
        return 0
    with ProcessPoolExecutor(a.jobs, mp_context=mp.get_context('fork')) as pool:
        for suite in wanted:
            write(suite, pool.map, a.seed, out)
    return 0


def write(suite: str, map_, seed: int = SEED, out: Path = OUT) -> None:
    """Generate every scenario of ``suite`` at ``seed`` (``map_``: this process's map or a
    pool's) and write its file into ``out``."""
    n = SIZES[suite]
    docs = [scenario_to_dict(s) for s in map_(functools.partial(generate, suite, seed), range(n))]
    path = out / (f'{suite}.yaml.gz' if out == OUT and seed == SEED else f'{suite}_s{seed}.yaml.gz')
    # mtime=0: the same scenarios give the same bytes, so git sees no change.
    with open(path, 'wb') as raw, gzip.GzipFile(fileobj=raw, mode='wb', mtime=0) as f:
        f.write(yaml.safe_dump_all(docs, sort_keys=False, default_flow_style=None,
                                   width=100).encode())
    print(f'{path}: {n} scenarios, {path.stat().st_size} bytes', file=sys.stderr)

if __name__ == '__main__':
    raise SystemExit(main())
