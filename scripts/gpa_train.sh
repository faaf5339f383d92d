#!/usr/bin/env bash
# Train the GPA (DQN on the graph joint state, paper table 1) with the shipped LEA in the loop:
#   scripts/gpa_train.sh [--seed 1] [--variant gnn|mlp|coverage_only|enhance_reward|pair|residual|finetune|rl_only] [--ship] [trainer args]
#
# --variant picks the evaluation's learned planners (issue 11): gnn (default, the paper's), mlp
# (table 3: --arch mlp) or coverage_only (table 4: --coverage-weight 1.0); the ablations train
# exactly as gnn otherwise; enhance_reward goes beyond the paper: the reward adds a bonus per
# target the success rule confirms (--enhance-bonus 1.0) and episodes end as in the evaluation
# (--end-when all_enhanced --max-episode-time 30). pair (issue 22) is the pair-head network
# trained by DAgger imitation of the oracle's choices among the tracks (train_gpa_imitation, its
# own arguments); residual is pair with --prior (its scores a residual on the Hungarian cost).
# finetune starts from weights/residual_s<seed>.pt and fine-tunes it on the episode score
# (train_gpa_finetune: search with shared noise, then training on the decisions that won);
# rl_only does the same from a fresh residual network, which decides as Hungarian (--init '').
# Their files are named <variant>_s<seed> (weights/mlp_s1.pt,
# doc/mlp_log_s1.json, doc/mlp_curve_s1.png); gnn keeps the names below.
#
# The run lives in out/gpa_train/s<seed>/; its weights go to weights/gpa_s<seed>.pt and its log
# and curve to src/ptz_gpa_node/doc/training_log_s<seed>.json and training_curve_s<seed>.png.
# --ship (gnn, pair, residual, finetune or rl_only) also copies the weights to weights/gpa.pt, which gpa_node loads by default.
# The default is pair seed 2 (best validation VERA of the three pair seeds, issue 22); the
# paper's DQN was the default before (gnn seed 3, best greedy validation VERA of its three) and
# stays as weights/gpa_s3.pt. Every seed is shipped as <variant>_s<seed>.pt for the mean +- std.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
seed=1
ship=0
variant=gnn
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seed) seed="$2"; shift 2 ;;
    --ship) ship=1; shift ;;
    --variant) variant="$2"; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "gpa_train: --seed must be a non-negative integer, got '$seed'" >&2; exit 2; }
trainer=train_gpa
produced=gpa.pt
case "$variant" in
  gnn) flags=(); weights="gpa_s$seed.pt"; log="training_log_s$seed.json"; curve="training_curve_s$seed.png" ;;
  pair) flags=(); trainer=train_gpa_imitation; produced=pair.pt
    weights="pair_s$seed.pt"; log="pair_log_s$seed.json"; curve="pair_curve_s$seed.png" ;;
  residual) flags=(--prior true); trainer=train_gpa_imitation; produced=pair.pt
    weights="residual_s$seed.pt"; log="residual_log_s$seed.json"; curve="residual_curve_s$seed.png" ;;
  finetune|rl_only) trainer=train_gpa_finetune; produced=pair.pt
    if [[ $variant == finetune ]]; then flags=(--init "residual_s$seed.pt"); else flags=(--init ''); fi
    weights="${variant}_s$seed.pt"; log="${variant}_log_s$seed.json"; curve="${variant}_curve_s$seed.png" ;;
  mlp|coverage_only|enhance_reward)
    case "$variant" in
      mlp) flags=(--arch mlp) ;;
      coverage_only) flags=(--coverage-weight 1.0) ;;
      enhance_reward) flags=(--enhance-bonus 1.0 --end-when all_enhanced --max-episode-time 30) ;;
    esac
    weights="${variant}_s$seed.pt"; log="${variant}_log_s$seed.json"; curve="${variant}_curve_s$seed.png"
    [[ $ship -eq 0 ]] || { echo "gpa_train: --ship is for the gnn, pair, residual, finetune and rl_only variants (gpa_node's default weights)" >&2; exit 2; } ;;
  *) echo "gpa_train: --variant must be gnn, mlp, coverage_only, enhance_reward, pair, residual, finetune or rl_only, got '$variant'" >&2; exit 2 ;;
esac
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
run="$ROOT/out/gpa_train/${variant}_s$seed"
rm -rf "$run"
install/ptz_lab/lib/ptz_lab/$trainer --seed "$seed" --out-dir "$run" "${flags[@]}" "${extra[@]}"
pkg="$ROOT/src/ptz_gpa_node"
mkdir -p "$pkg/ptz_gpa_node/weights" "$pkg/doc"
cp "$run/$produced" "$pkg/ptz_gpa_node/weights/$weights"
cp "$run/log.json" "$pkg/doc/$log"
cp "$run/curve.png" "$pkg/doc/$curve"
if [[ $ship -eq 1 ]]; then
  cp "$run/$produced" "$pkg/ptz_gpa_node/weights/gpa.pt"
  echo "gpa_train: seed $seed shipped as weights/gpa.pt" >&2
fi
echo "gpa_train: weights/$weights, doc/$log and doc/$curve written" >&2
