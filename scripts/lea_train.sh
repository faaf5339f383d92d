#!/usr/bin/env bash
# Train an LEA policy on the simulator (base + complex scenarios mixed, suite seeds 100..999):
#   scripts/lea_train.sh [--algo dqn|pdqn|dqfd|mpdqn|menu] [--seed 1] [--budget N] [--ship] [train args]
#
# --algo   dqn: double DQN over the (type x duration grid) actions (train_lea);
#          pdqn: P-DQN, a continuous duration per type (train_lea_pdqn); both on 16 LeaEnv;
#          dqfd: rule demonstrations + double DQN on the batched env (train_lea_dqfd);
#          mpdqn: rule demonstrations + MP-DQN on the batched env (train_lea_mpdqn);
#          the last two take --types paper|compound (default compound) among the train args;
#          menu: double DQN choosing an entry of the rule menu per decision (a residual on the
#          rule: train_lea_dqfd --menu true from scratch, epsilon 1 -> 0.05, no demonstrations).
# --budget environment decisions (train_*'s --total-timesteps; default 400000 for dqn/pdqn,
#          2000000 for dqfd/mpdqn)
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
budget=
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
  dqn) exe=train_lea; budget=${budget:-400000} ;;
  pdqn) exe=train_lea_pdqn; budget=${budget:-400000} ;;
  dqfd) exe=train_lea_dqfd; budget=${budget:-2000000} ;;
  mpdqn) exe=train_lea_mpdqn; budget=${budget:-2000000} ;;
  menu) exe=train_lea_dqfd; budget=${budget:-1000000}
        extra=(--menu true --demo-decisions 0 --pretrain-steps 0 --demo-fraction 0
               --margin-weight 0 --start-e 1.0 --end-e 0.05 --exploration-fraction 0.5
               --eval-every 200000 --eval-cases 150 "${extra[@]}") ;;
  *) echo "lea_train: --algo must be dqn, pdqn, dqfd, mpdqn or menu, got '$algo'" >&2; exit 2 ;;
esac
# The batched trainers' files are named by variant and seed: lea_<algo>_<types>_s<seed>.
tag=$algo
if [[ $algo == dqfd || $algo == mpdqn ]]; then
  types=compound
  for ((i = 0; i < ${#extra[@]}; i++)); do
    [[ ${extra[$i]} == --types ]] && types=${extra[$((i + 1))]:-}
  done
  tag="${algo}_${types}_s$seed"
elif [[ $algo == menu ]]; then
  tag="menu_s$seed"
fi
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
run="$ROOT/out/lea_train/$tag"
rm -rf "$run"
install/ptz_lab/lib/ptz_lab/$exe --seed "$seed" --total-timesteps "$budget" \
  --progress false --out-dir "$run" "${extra[@]}"
pkg="$ROOT/src/ptz_lea_node"
best="$run/lea_$algo.pt"
[[ $algo == menu ]] && best="$run/lea_dqfd.pt"
cp "$best" "$pkg/ptz_lea_node/weights/lea_$tag.pt"
cp "$run/training_log.json" "$pkg/doc/training_log_$tag.json"
cp "$run/training_curve.png" "$pkg/doc/training_curve_$tag.png"
if [[ $ship -eq 1 ]]; then
  cp "$best" "$pkg/ptz_lea_node/weights/lea.pt"
  echo "lea_train: $tag shipped as weights/lea.pt" >&2
fi
echo "lea_train: weights/lea_$tag.pt, doc/training_log_$tag.json and the curve written; next:" \
     "scripts/lea_eval.sh --weights $pkg/ptz_lea_node/weights/lea_$tag.pt --out-dir out/eval_$tag" >&2
