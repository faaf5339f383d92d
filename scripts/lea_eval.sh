#!/usr/bin/env bash
# The LEA acceptance measurement: trained / rule / no-op on 200 seeded in-view cases and 200
# out-of-view-with-bearing cases (eval seed 0, never seen in training). Prints the JSON and
# writes it to src/ptz_lea_node/doc/evaluation.json.
#   scripts/lea_eval.sh [--cases 200] [--seed 0]   (extra arguments go to eval_lea)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
install/ptz_lea_node/lib/ptz_lea_node/eval_lea --cases 200 --seed 0 \
  --policies trained,rule,noop --out "$ROOT/src/ptz_lea_node/doc/evaluation.json" "$@"
