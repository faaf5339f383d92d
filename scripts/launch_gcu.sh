#!/usr/bin/env bash
# Launch the global compute unit (GCU): gpa_node, the planner that fuses every camera's
# detections and assigns each camera's LEA a target. The cameras run elsewhere
# (scripts/launch_lcu.sh per camera, or the simulator: scripts/launch_sim.sh).
#
#   scripts/launch_gcu.sh [--cameras cam0,cam1,cam2] [--params FILE]... [--weights FILE]
#                         [--duration S] [--respawn N] [--log-dir DIR]
#
#   --cameras IDS    comma-separated camera ids to plan for (default: the files' camera_ids,
#                    or gpa_node's cam0,cam1,cam2)
#   --params FILE    gpa_node's ROS parameter files, in order (config/gpa.yaml documents them;
#                    example: share/ptz_gpa_node/config/examples/gcu.yaml)
#   --weights FILE   the planner's weights (default: the files', or the shipped gpa.pt)
#   --duration S     stop after S seconds (0, the default: run until Ctrl-C)
#   --respawn N       start a node that died again, up to N times each (backoff 0.5 s doubling,
#                     at most 5 s); 0, the default: a node that dies stops the launcher
#   --log-dir DIR    gpa_node.log and "pids" there: "launcher PID" (this script), then
#                    "gpa_node PID" (default out/launch/gcu-<time>); and gpa_state.pkl, the
#                    planner's checkpoint, which a gpa_node started again within 30 s resumes
#
# Options given here come after the parameter files and win. gpa_node's first ERROR line and
# every FATAL line are copied here, prefixed with its name. Ctrl-C or SIGTERM (to this script:
# the launcher pid in "pids") stops gpa_node; exit status 0 when it stopped cleanly, 1 when it
# died or did not stop cleanly, 2 for bad arguments.
set -euo pipefail
LAUNCH_NAME=launch_gcu
# shellcheck source=launch_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/launch_common.sh"

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
cameras='' weights='' duration=0 log_dir=''
files=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cameras) launch_need "$1" $#; cameras=$2; shift 2 ;;
    --params) launch_need "$1" $#; launch_check_file "$1" "$2"; files+=("$2"); shift 2 ;;
    --weights) launch_need "$1" $#; launch_check_file "$1" "$2"; weights=$2; shift 2 ;;
    --duration) launch_need "$1" $#; launch_check_seconds "$1" "$2"; duration=$2; shift 2 ;;
    --respawn) launch_need "$1" $#; launch_check_respawn "$1" "$2"; shift 2 ;;
    --log-dir) launch_need "$1" $#; log_dir=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) launch_fail "unknown argument '$1' (see --help)" ;;
  esac
done
if [[ -n "$cameras" ]]; then
  IFS=, read -r -a cam_list <<< "$cameras"
  (( ${#cam_list[@]} > 0 )) || launch_fail "--cameras needs at least one camera id"
  declare -A seen=()
  for cam in "${cam_list[@]}"; do
    launch_check_name --cameras "$cam"
    [[ -z "${seen[$cam]:-}" ]] || launch_fail "--cameras: '$cam' is listed twice"
    seen[$cam]=1
  done
fi
log_dir=${log_dir:-$LAUNCH_ROOT/out/launch/gcu-$(date +%Y%m%d-%H%M%S)}

launch_init "$log_dir"
gpa_exe=$(launch_exe ptz_gpa_node gpa_node)
# The planner's checkpoint (before the files, which may change it): a gpa_node restarted within
# resume_max_age (30 s), by --respawn or by running this again with the same --log-dir, keeps
# its targets' ids.
gpa_args=(--ros-args -p "state_file:=$LAUNCH_LOG_DIR/gpa_state.pkl")
launch_params_args gpa_args "${files[@]}"
[[ -n "$cameras" ]] && gpa_args+=(-p "camera_ids:=[$cameras]")
[[ -n "$weights" ]] && gpa_args+=(-p "weights:=$weights")

launch_start gpa_node "$gpa_exe" "${gpa_args[@]}"
echo "$LAUNCH_NAME: gpa_node planning for ${cameras:-its configured cameras}; log in $LAUNCH_LOG_DIR" >&2
status=0
launch_supervise "$duration" || status=$?
exit "$status"
