#!/usr/bin/env bash
# Train the flat MADDPG baseline (paper table 2) on the camera-level env, one seed:
#   scripts/maddpg_train.sh [--seed 1] [--ship] [train_maddpg args, e.g. --episodes 1000]
#
# The run lives in out/maddpg_train/s<seed>/ (log.json, curve.png, maddpg.pt). --ship copies the
# actors to src/ptz_gpa_node/ptz_gpa_node/weights/maddpg_s<seed>.pt and the log and curve to
# src/ptz_gpa_node/doc/maddpg_log_s<seed>.json and maddpg_curve_s<seed>.png. Seeds 1-3 are
# shipped for the mean +- std over seeds; run them one at a time on a shared machine (each is
# single-threaded, and the budget is CPU time).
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
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "maddpg_train: --seed must be a non-negative integer, got '$seed'" >&2; exit 2; }
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
run="$ROOT/out/maddpg_train/s$seed"
rm -rf "$run"
install/ptz_lab/lib/ptz_lab/train_maddpg --seed "$seed" --out-dir "$run" "${extra[@]}"
if [[ $ship -eq 1 ]]; then
  pkg="$ROOT/src/ptz_gpa_node"
  mkdir -p "$pkg/ptz_gpa_node/weights" "$pkg/doc"
  cp "$run/maddpg.pt" "$pkg/ptz_gpa_node/weights/maddpg_s$seed.pt"
  cp "$run/log.json" "$pkg/doc/maddpg_log_s$seed.json"
  cp "$run/curve.png" "$pkg/doc/maddpg_curve_s$seed.png"
  echo "maddpg_train: seed $seed shipped as weights/maddpg_s$seed.pt, doc/maddpg_log_s$seed.json and the curve" >&2
else
  echo "maddpg_train: seed $seed written to $run (not shipped; --ship copies it into the package)" >&2
fi
