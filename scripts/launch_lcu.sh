#!/usr/bin/env bash
# Launch one camera's local compute unit (LCU): its PTZ driver and its lea_node, both in the
# camera's namespace /<cam_id>. The planner (gpa_node) runs elsewhere: scripts/launch_gcu.sh.
#
#   scripts/launch_lcu.sh --driver pelco|onvif|none [--camera cam0] [--driver-params FILE]...
#                         [--lea-params FILE]... [--sim-detections]
#                         [--policy trained|rule|zoom_only|noop]
#                         [--no-standalone] [--duration S] [--respawn N] [--log-dir DIR]
#
#   --driver D         pelco: pelco_driver_node (Pelco-D on a serial port); onvif:
#                      onvif_driver_node (an ONVIF camera); see src/ptz_pelco_driver/README.md;
#                      none: lea_node only, the head and video come from the network (the
#                      simulator's sim_node on another host, or a driver started separately)
#   --camera ID        the camera id and namespace (default cam0)
#   --driver-params F  the driver's ROS parameter files, in order (port, address, baudrate or
#                      host, credentials_file, calibration, limits, mount pose ...); not with none
#   --lea-params F     lea_node's parameter files, in order (detector_backend onnx|hog and its
#                      weights for a real camera; the camera's video must be on /<cam>/image_raw;
#                      example: share/ptz_lea_node/config/examples/lea_onnx.yaml). Without any,
#                      the LEA would run its default sim detector, which waits for a simulator's
#                      detections: refused unless --sim-detections says that one publishes them
#   --sim-detections   the LEA takes the simulator's detections from /<cam>/sim/detections
#                      (detector_backend sim, over the files): for a camera that a sim_node on
#                      another host stands in for
#   --policy P         the LEA's policy (default: the files' or lea_node's, trained)
#   --no-standalone    the LEA waits for the planner instead of enhancing on its own after 5 s
#                      without /gpa/assignments (the default keeps that fallback for an LCU
#                      that loses its GCU)
#   --duration S       stop after S seconds (0, the default: run until Ctrl-C)
#   --respawn N        start a node that died again, up to N times each (backoff 0.5 s doubling,
#                      at most 5 s); 0, the default: a node that dies stops the launcher
#   --log-dir DIR      one log per node there, and "pids": "launcher PID" (this script) first,
#                      then "NAME PID" per node (default out/launch/lcu-<cam>-<time>)
#
# Options given here come after the parameter files and win. Each node's first ERROR line and
# every FATAL line are copied here, prefixed with its name. Ctrl-C or SIGTERM (to this script,
# e.g. kill -INT the launcher pid in "pids") stops the LEA, then the driver (which stops the
# head); exit status 0 when all stopped cleanly, 1 when a node died (the other is then stopped
# too) or did not stop cleanly, 2 for bad arguments. When the driver dies by itself, the
# launcher first runs it once more with stop_and_exit:=true, which sends the head a Stop (a
# Pelco-D head, or an ONVIF camera that ignores ContinuousMove's Timeout, would otherwise keep
# moving).
set -euo pipefail
LAUNCH_NAME=launch_lcu
# shellcheck source=launch_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/launch_common.sh"

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
driver='' camera=cam0 policy='' standalone='' duration=0 log_dir='' sim_detections=''
driver_files=() lea_files=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --driver) launch_need "$1" $#; launch_check_choice "$1" "$2" pelco onvif none; driver=$2; shift 2 ;;
    --camera) launch_need "$1" $#; launch_check_name "$1" "$2"; camera=$2; shift 2 ;;
    --driver-params) launch_need "$1" $#; launch_check_file "$1" "$2"; driver_files+=("$2"); shift 2 ;;
    --lea-params) launch_need "$1" $#; launch_check_file "$1" "$2"; lea_files+=("$2"); shift 2 ;;
    --sim-detections) sim_detections=1; shift ;;
    --policy) launch_need "$1" $#; launch_check_choice "$1" "$2" trained rule zoom_only noop
              policy=$2; shift 2 ;;
    --no-standalone) standalone=false; shift ;;
    --duration) launch_need "$1" $#; launch_check_seconds "$1" "$2"; duration=$2; shift 2 ;;
    --respawn) launch_need "$1" $#; launch_check_respawn "$1" "$2"; shift 2 ;;
    --log-dir) launch_need "$1" $#; log_dir=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) launch_fail "unknown argument '$1' (see --help)" ;;
  esac
done
[[ -n "$driver" ]] || launch_fail "--driver pelco|onvif|none is required (see --help)"
[[ "$driver" == none && ${#driver_files[@]} -gt 0 ]] \
  && launch_fail "--driver-params: there is no driver to give them to with --driver none"
# An LCU has no simulator, so the LEA's default detector would hear nothing and stay idle.
[[ ${#lea_files[@]} -eq 0 && -z "$sim_detections" ]] \
  && launch_fail "without --lea-params the LEA would run the sim detector, which waits for a simulator on /$camera/sim/detections: give --lea-params with detector_backend onnx or hog (see install/ptz_lea_node/share/ptz_lea_node/config/examples/lea_onnx.yaml), or --sim-detections if a sim_node publishes them"
log_dir=${log_dir:-$LAUNCH_ROOT/out/launch/lcu-$camera-$(date +%Y%m%d-%H%M%S)}

launch_init "$log_dir"
[[ "$driver" != none ]] && driver_exe=$(launch_exe ptz_pelco_driver "${driver}_driver_node")
lea_exe=$(launch_exe ptz_lea_node lea_node)

driver_args=(--ros-args)
launch_params_args driver_args "${driver_files[@]}"
driver_args+=(-r "__ns:=/$camera")

lea_args=(--ros-args)
launch_params_args lea_args "${lea_files[@]}"
[[ -n "$policy" ]] && lea_args+=(-p "policy:=$policy")
[[ -n "$standalone" ]] && lea_args+=(-p "standalone:=$standalone")
[[ -n "$sim_detections" ]] && lea_args+=(-p detector_backend:=sim)
lea_args+=(-r "__ns:=/$camera")

if [[ "$driver" == none ]]; then
  launch_start lea_node "$lea_exe" "${lea_args[@]}"
  echo "$LAUNCH_NAME: camera $camera: lea_node in /$camera, head and video from the network (no driver here); logs in $LAUNCH_LOG_DIR" >&2
else
  launch_start "${driver}_driver_node" "$driver_exe" "${driver_args[@]}"
  # A driver that dies cannot stop its camera: a Pelco-D head goes on with its last move for
  # ever, and some ONVIF cameras ignore the Timeout of the ContinuousMove they were given
  # (ipycam 1.3.0). The same node, same parameters, sends one Stop.
  launch_on_death "${driver}_driver_node" "$driver_exe" "${driver_args[@]}" -p stop_and_exit:=true
  launch_start lea_node "$lea_exe" "${lea_args[@]}"
  echo "$LAUNCH_NAME: camera $camera: ${driver}_driver_node and lea_node in /$camera; logs in $LAUNCH_LOG_DIR" >&2
fi
status=0
launch_supervise "$duration" || status=$?
exit "$status"
