#!/usr/bin/env bash
# Train an LEA policy on the simulator (base + complex scenarios mixed, suite seeds 100..999):
#   scripts/lea_train.sh [--algo dqn|pdqn] [--seed 1] [--budget 400000] [--ship] [train args]
#
# --algo   dqn: double DQN over the (type x duration grid) actions (train_lea);
#          pdqn: P-DQN, a continuous duration per type (train_lea_pdqn). Same budget, same envs.
# --budget environment decisions (train_*'s --total-timesteps; default 400000 for both)
# --ship   also copy the best weights to the package's shipped policy (weights/lea.pt); without
#          it they go to weights/lea_<algo>.pt only, so both variants can be evaluated first
#          (scripts/lea_eval.sh --weights ...) and the winner shipped afterwards.
# The run lives in out/lea_train/<algo>-s<seed>/; its log and curve are copied to
# src/ptz_lea_node/doc/training_log_<algo>.json and training_curve_<algo>.png.
# Any other argument goes to the trainer (e.g. --num-envs 8, --eval-every 50000).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
algo=dqn
seed=1
budget=400000
ship=0
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --algo) algo="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --budget) budget="$2"; shift 2 ;;
    --ship) ship=1; shift ;;
    *) extra+=("$1"); shift ;;
  esac
done
case "$algo" in
  dqn) exe=train_lea ;;
  pdqn) exe=train_lea_pdqn ;;
  *) echo "lea_train: --algo must be dqn or pdqn, got '$algo'" >&2; exit 2 ;;
esac
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
run="$ROOT/out/lea_train/$algo-s$seed"
rm -rf "$run"
install/ptz_lab/lib/ptz_lab/$exe --seed "$seed" --total-timesteps "$budget" \
  --progress false --out-dir "$run" "${extra[@]}"
pkg="$ROOT/src/ptz_lea_node"
cp "$run/lea_$algo.pt" "$pkg/ptz_lea_node/weights/lea_$algo.pt"
cp "$run/training_log.json" "$pkg/doc/training_log_$algo.json"
cp "$run/training_curve.png" "$pkg/doc/training_curve_$algo.png"
if [[ $ship -eq 1 ]]; then
  cp "$run/lea_$algo.pt" "$pkg/ptz_lea_node/weights/lea.pt"
  echo "lea_train: $algo shipped as weights/lea.pt" >&2
fi
echo "lea_train: weights/lea_$algo.pt, doc/training_log_$algo.json and the curve written; next:" \
     "scripts/lea_eval.sh --weights $pkg/ptz_lea_node/weights/lea_$algo.pt --out-dir out/eval_$algo" >&2
