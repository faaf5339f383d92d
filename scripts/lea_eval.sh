#!/usr/bin/env bash
# The LEA acceptance measurement on both suites: trained / rule / rule_compound / menu_random / zoom_only /
# no-op (and any --variants NAME=PATH,...) on seeded
# in-view and out-of-view-with-bearing cases (case seed 0: never used by training, which draws
# suite seeds 100..999, nor by its validation, seed 50). Writes one JSON per suite:
#   <out-dir>/evaluation_base.json and <out-dir>/evaluation_complex.json
#
#   scripts/lea_eval.sh [--weights PATH] [--out-dir DIR] [--cases 200] [--seed 0] [--jobs 2]
#                       [eval_lea args, e.g. --variants dqfd=weights/lea_dqfd_compound_s1.pt]
#
# --weights: any weights file (dqn, pdqn or menu) (default: the package's shipped weights/lea.pt);
# --out-dir: default src/ptz_lea_node/doc (the shipped tables); evaluate a candidate elsewhere,
#            e.g. scripts/lea_eval.sh --weights out/lea_train/pdqn-s1/lea_pdqn.pt --out-dir out/eval_pdqn
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
out_dir="$ROOT/src/ptz_lea_node/doc"
cases=200
seed=0
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out-dir) out_dir="$2"; shift 2 ;;
    --cases) cases="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --weights) [[ -f "$2" ]] || { echo "lea_eval: no weights file $2" >&2; exit 2; }
               extra+=(--weights "$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"); shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
mkdir -p "$out_dir"
for suite in base complex; do
  start=$SECONDS
  install/ptz_lab/lib/ptz_lab/eval_lea --suite "$suite" --seed "$seed" --cases "$cases" \
    --policies trained,rule,rule_compound,menu_random,zoom_only,noop --kinds in_view,out_of_view \
    --out "$out_dir/evaluation_$suite.json" "${extra[@]}" > /dev/null
  echo "lea_eval: $suite -> $out_dir/evaluation_$suite.json ($((SECONDS - start)) s)" >&2
done
