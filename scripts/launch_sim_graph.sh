#!/usr/bin/env bash
# Shell launcher of the simulated camera graph (no ros2 launch needed): one sim_node standing in
# for every camera of the scenario, and one lea_node per camera in its namespace /<cam_id>.
#
#   scripts/launch_sim_graph.sh [--scenario demo] [--seed 0] [--policy trained|rule|noop]
#                               [--duration S] [--log-dir DIR] [--lockstep]
#
# --duration 0 (the default) runs until Ctrl-C. Every child is stopped (SIGINT, then SIGKILL)
# when this script exits for any reason. Logs go to <log-dir>/<node>.log.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scenario=demo seed=0 policy=trained duration=0 log_dir="$ROOT/out/graph" lockstep=false
usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-0}"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --policy) policy="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --log-dir) log_dir="$2"; shift 2 ;;
    --lockstep) lockstep=true; shift ;;
    -h|--help) usage 0 ;;
    *) echo "launch_sim_graph: unknown argument '$1'" >&2; usage 2 >&2 ;;
  esac
done
case "$policy" in trained|rule|noop) ;; *) echo "launch_sim_graph: --policy must be trained, rule or noop (got '$policy')" >&2; exit 2 ;; esac
[[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "launch_sim_graph: --duration must be seconds >= 0 (got '$duration')" >&2; exit 2; }

set +u; source "$ROOT/scripts/env.sh"; set -u
mkdir -p "$log_dir"

# Camera ids of the scenario, from the simulator's own loader (a bad scenario fails here, clearly).
cams="$(python - "$scenario" <<'PY'
import sys
from ptz_sim_node.catalog import resolve
from ptz_sim_node.scenario import ScenarioError
try:
    print(' '.join(c.id for c in resolve(sys.argv[1]).cameras))
except (ScenarioError, OSError) as e:
    sys.exit(f'launch_sim_graph: {e}')
PY
)"

pids=()
cleanup() {
  trap - EXIT INT TERM
  for pid in "${pids[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    alive=0; for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [[ $alive == 0 ]] && break; sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT TERM

lib="$ROOT/install"
"$lib/ptz_sim_node/lib/ptz_sim_node/sim_node" --ros-args \
  -p scenario:="$scenario" -p seed:="$seed" -p lockstep:="$lockstep" > "$log_dir/sim_node.log" 2>&1 &
pids+=($!)
for cam in $cams; do
  "$lib/ptz_lea_node/lib/ptz_lea_node/lea_node" --ros-args -r __ns:="/$cam" -r __node:=lea_node \
    -p policy:="$policy" > "$log_dir/lea_node_$cam.log" 2>&1 &
  pids+=($!)
done
echo "launch_sim_graph: scenario '$scenario' cameras [$cams], policy $policy, logs in $log_dir" >&2

if [[ "$duration" == 0 ]]; then
  wait -n "${pids[@]}" || true
  echo "launch_sim_graph: a node exited; stopping the graph (see $log_dir)" >&2
  exit 1
fi
end=$(( $(date +%s) + ${duration%.*} ))
while (( $(date +%s) < end )); do
  for pid in "${pids[@]}"; do
    kill -0 "$pid" 2>/dev/null || { echo "launch_sim_graph: node pid $pid died early (see $log_dir)" >&2; exit 1; }
  done
  sleep 0.5
done
