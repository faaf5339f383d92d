#!/usr/bin/env bash
# Retrain the shipped LEA policy exactly as documented in src/ptz_lea_node/README.md and put the
# result into the package: weights, training log and curve.
#   scripts/lea_train.sh [extra train_lea arguments, e.g. --seed 2]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
run="$ROOT/out/lea_train"
rm -rf "$run"
install/ptz_lea_node/lib/ptz_lea_node/train_lea --seed 1 --progress false --out-dir "$run" "$@"
pkg="$ROOT/src/ptz_lea_node"
cp "$run/lea_dqn.pt" "$pkg/ptz_lea_node/weights/lea_dqn.pt"
cp "$run/training_log.json" "$run/training_curve.png" "$pkg/doc/"
echo "lea_train: weights and curve copied into $pkg; run scripts/lea_eval.sh next" >&2
