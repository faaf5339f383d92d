#!/usr/bin/env bash
# Train the GPA (DQN on the graph joint state, paper table 1) with the shipped LEA in the loop:
#   scripts/gpa_train.sh [--seed 1] [--ship] [train_gpa args, e.g. --episodes 1000]
#
# The run lives in out/gpa_train/s<seed>/; its weights go to weights/gpa_s<seed>.pt and its log
# and curve to src/ptz_gpa_node/doc/training_log_s<seed>.json and training_curve_s<seed>.png.
# --ship also copies the weights to weights/gpa.pt, which gpa_node and evaluation load by default.
# The shipped weights are seed 3 (best greedy validation VERA of the three); seeds 1-3 are all
# shipped as weights/gpa_s<seed>.pt for the mean +- std over seeds.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
seed=1
ship=0
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seed) seed="$2"; shift 2 ;;
    --ship) ship=1; shift ;;
    *) extra+=("$1"); shift ;;
  esac
done
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "gpa_train: --seed must be a non-negative integer, got '$seed'" >&2; exit 2; }
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
run="$ROOT/out/gpa_train/s$seed"
rm -rf "$run"
install/ptz_gpa_node/lib/ptz_gpa_node/train_gpa --seed "$seed" --out-dir "$run" "${extra[@]}"
pkg="$ROOT/src/ptz_gpa_node"
mkdir -p "$pkg/ptz_gpa_node/weights" "$pkg/doc"
cp "$run/gpa.pt" "$pkg/ptz_gpa_node/weights/gpa_s$seed.pt"
cp "$run/log.json" "$pkg/doc/training_log_s$seed.json"
cp "$run/curve.png" "$pkg/doc/training_curve_s$seed.png"
if [[ $ship -eq 1 ]]; then
  cp "$run/gpa.pt" "$pkg/ptz_gpa_node/weights/gpa.pt"
  echo "gpa_train: seed $seed shipped as weights/gpa.pt" >&2
fi
echo "gpa_train: weights/gpa_s$seed.pt, doc/training_log_s$seed.json and the curve written" >&2
