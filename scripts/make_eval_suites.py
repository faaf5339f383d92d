#!/usr/bin/env python3
"""Write the evaluation's shipped suite files: every scenario of the base, complex and scale
suites at suite seed 0 (never trained on: training draws seed 100, validation seed 50), as one
gzipped multi-document YAML per suite, src/ptz_lab/ptz_lab/suites/<suite>.yaml.gz.

    source scripts/env.sh && python scripts/make_eval_suites.py [--suites dispatch]

`evaluate` without --seed reads these files, so a table can be reproduced even after the
generator changes; tests/lab/test_evaluate.py checks that they still equal the generator's
output.
"""
from __future__ import annotations

import argparse
import gzip
import sys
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
    a = ap.parse_args(argv)
    wanted = [x.strip() for x in a.suites.split(',') if x.strip()]
    unknown = [x for x in wanted if x not in SIZES]
    if unknown or not wanted:
        ap.error(f'--suites: {unknown or "(none)"} not among {",".join(SIZES)}')
    OUT.mkdir(parents=True, exist_ok=True)
    for suite in wanted:
        n = SIZES[suite]
        docs = [scenario_to_dict(generate(suite, SEED, i)) for i in range(n)]
        path = OUT / f'{suite}.yaml.gz'
        # mtime=0: the same scenarios give the same bytes, so git sees no change.
        with open(path, 'wb') as raw, gzip.GzipFile(fileobj=raw, mode='wb', mtime=0) as f:
            f.write(yaml.safe_dump_all(docs, sort_keys=False, default_flow_style=None,
                                       width=100).encode())
        print(f'{path}: {n} scenarios, {path.stat().st_size} bytes', file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
