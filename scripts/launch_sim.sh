#!/usr/bin/env bash
# Launch the simulated camera graph: one sim_node standing in for every camera and driver of the
# scenario, one lea_node per camera in its namespace /<cam_id>, and the planner gpa_node.
#
#   scripts/launch_sim.sh [--scenario demo] [--seed 0] [--policy trained|rule|zoom_only|noop]
#                         [--pooled] [--no-gpa] [--standalone] [--duration S] [--respawn N] [--log-dir DIR]
#                         [--sim-params FILE]... [--lea-params FILE]... [--gpa-params FILE]...
#
#   --scenario NAME|PATH|suite:<base|complex|scale>:<seed>:<index>   (sim_node's scenario)
#   --seed N          sim_node's noise seed
#   --policy P        every LEA's policy (default: the LEA parameter files' or lea_node's, trained)
#   --pooled          all LEAs in ONE process on one executor (lea_pool), for many cameras
#   --no-gpa          no planner: the LEAs run in standalone mode
#   --standalone      keep the LEAs' standalone fallback (off by default while gpa_node plans)
#   --duration S      stop everything after S seconds (0, the default: run until Ctrl-C)
#   --respawn N       start a node that died again, up to N times each (backoff 0.5 s doubling,
#                     at most 5 s); 0, the default: a node that dies stops the launcher
#   --log-dir DIR     one log per node there, and "pids": "launcher PID" (this script) first,
#                     then "NAME PID" per node (default out/launch/sim-<time>); gpa_state.pkl,
#                     the planner's checkpoint, which a respawned gpa_node resumes
#   --*-params FILE   ROS parameter files of sim_node / each LEA / gpa_node, in order; a file's
#                     /<cam>/lea_node: section reaches one camera's LEA (pooled or not)
#
# The launcher's defaults (LEA standalone off) come before the files and can be overridden by
# them; the options given here (scenario, seed, policy, gpa camera_ids from the scenario) come
# after them and win. Each node's first ERROR line and every FATAL line are copied here,
# prefixed with its name. Ctrl-C or SIGTERM (to this script: the launcher pid in "pids") stops
# every node (SIGINT, then SIGKILL after LAUNCH_STOP_TIMEOUT s); exit status 0 when all
# stopped cleanly, 1 when a node died (the others are then stopped too) or did not stop
# cleanly, 2 for bad arguments.
set -euo pipefail
LAUNCH_NAME=launch_sim
# shellcheck source=launch_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/launch_common.sh"

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
scenario=demo seed=0 policy='' pooled=false gpa=true standalone=false duration=0 log_dir=''
sim_files=() lea_files=() gpa_files=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) launch_need "$1" $#; scenario=$2; shift 2 ;;
    --seed) launch_need "$1" $#; launch_check_uint "$1" "$2"; seed=$2; shift 2 ;;
    --policy) launch_need "$1" $#; launch_check_choice "$1" "$2" trained rule zoom_only noop
              policy=$2; shift 2 ;;
    --pooled) pooled=true; shift ;;
    --no-gpa) gpa=false; shift ;;
    --standalone) standalone=true; shift ;;
    --duration) launch_need "$1" $#; launch_check_seconds "$1" "$2"; duration=$2; shift 2 ;;
    --respawn) launch_need "$1" $#; launch_check_respawn "$1" "$2"; shift 2 ;;
    --log-dir) launch_need "$1" $#; log_dir=$2; shift 2 ;;
    --sim-params) launch_need "$1" $#; launch_check_file "$1" "$2"; sim_files+=("$2"); shift 2 ;;
    --lea-params) launch_need "$1" $#; launch_check_file "$1" "$2"; lea_files+=("$2"); shift 2 ;;
    --gpa-params) launch_need "$1" $#; launch_check_file "$1" "$2"; gpa_files+=("$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) launch_fail "unknown argument '$1' (see --help)" ;;
  esac
done
[[ "$gpa" == false ]] && standalone=true
log_dir=${log_dir:-$LAUNCH_ROOT/out/launch/sim-$(date +%Y%m%d-%H%M%S)}

launch_init "$log_dir"
sim_exe=$(launch_exe ptz_sim_node sim_node)
lea_exe=$(launch_exe ptz_lea_node lea_node)
pool_exe=$(launch_exe ptz_lea_node lea_pool)
gpa_exe=$(launch_exe ptz_gpa_node gpa_node)

# Camera ids of the scenario, from the simulator's own ROS-free loader (a bad scenario fails
# here, in one line).
cams="$(python - "$scenario" <<'PY'
import sys
from ptz_sim_node.catalog import resolve
from ptz_sim_node.scenario import ScenarioError
try:
    print(' '.join(c.id for c in resolve(sys.argv[1]).cameras))
except (ScenarioError, OSError) as e:
    sys.exit(f'launch_sim: {e}')
PY
)" || exit 2
read -r -a cam_list <<< "$cams"
(( ${#cam_list[@]} > 0 )) || launch_fail "scenario '$scenario' has no cameras"

sim_args=(--ros-args)
launch_params_args sim_args "${sim_files[@]}"
sim_args+=(-p "scenario:=$scenario" -p "seed:=$seed")

lea_args=(--ros-args -p "standalone:=$standalone")
launch_params_args lea_args "${lea_files[@]}"
[[ -n "$policy" ]] && lea_args+=(-p "policy:=$policy")

csv=$(IFS=,; echo "${cam_list[*]}")
# The planner's checkpoint (before the files, which may change it): a gpa_node respawned within
# this launch resumes its targets' ids; one left by an earlier launch in this log dir is removed,
# as it belongs to another episode.
rm -f "$LAUNCH_LOG_DIR/gpa_state.pkl"
gpa_args=(--ros-args -p "state_file:=$LAUNCH_LOG_DIR/gpa_state.pkl")
launch_params_args gpa_args "${gpa_files[@]}"
gpa_args+=(-p "camera_ids:=[$csv]")

launch_start sim_node "$sim_exe" "${sim_args[@]}"
if [[ "$pooled" == true ]]; then
  launch_start lea_pool "$pool_exe" "${cam_list[@]}" "${lea_args[@]}"
else
  for cam in "${cam_list[@]}"; do
    launch_start "lea_node_$cam" "$lea_exe" "${lea_args[@]}" -r "__ns:=/$cam"
  done
fi
[[ "$gpa" == true ]] && launch_start gpa_node "$gpa_exe" "${gpa_args[@]}"

echo "$LAUNCH_NAME: scenario '$scenario' cameras [${cam_list[*]}], LEAs $([[ $pooled == true ]] && echo pooled || echo "one process each"), planner $([[ $gpa == true ]] && echo gpa_node || echo "none (standalone LEAs)"); logs in $LAUNCH_LOG_DIR" >&2
status=0
launch_supervise "$duration" || status=$?
exit "$status"
