# Shared code of the shell launchers (launch_sim.sh, launch_lcu.sh, launch_gcu.sh); sourced by
# them, never run. A launcher sets LAUNCH_NAME, checks its options with the launch_check_*
# functions (each failure: one line "<launcher>: ..." on stderr and exit status 2), then
#
#   launch_init LOG_DIR           # env.sh, the log dir, LOG_DIR/pids with "launcher PID"
#   launch_start NAME CMD...      # a child; its stdout+stderr will be in LOG_DIR/NAME.log
#   launch_on_death NAME CMD...   # run CMD once whenever child NAME dies by itself
#   launch_supervise DURATION     # execs the supervision; its exit status is the launcher's
#
# The supervision is Python, src/ptz_common/ptz_common/launcher.py (its docstring: the console,
# respawns, the stop order, the exit status), on ptz_common.supervisor, the one way this
# workspace starts and stops processes. launch_supervise execs it, so it keeps the launcher's
# pid: SIGINT or SIGTERM to that pid (or its group) stops everything, as Ctrl-C does.
#
# LAUNCH_RESPAWN (a launcher's --respawn N, default 0): a child that exits by itself is started
# again, same command and log (appended), up to N times, after LAUNCH_RESPAWN_DELAY_MS (500)
# doubling per restart, at most 5 s; "pids" gets a new "NAME PID" line (the last line of a name
# is its current process). LAUNCH_STOP_TIMEOUT (10 s): how long each child gets after its
# SIGINT before SIGTERM; LAUNCH_ON_DEATH_TIMEOUT (10 s): how long an after-death command may run.

LAUNCH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LAUNCH_INSTALL="$LAUNCH_ROOT/install"
LAUNCH_STOP_TIMEOUT="${LAUNCH_STOP_TIMEOUT:-10}"
LAUNCH_RESPAWN="${LAUNCH_RESPAWN:-0}"
LAUNCH_RESPAWN_DELAY_MS="${LAUNCH_RESPAWN_DELAY_MS:-500}"
LAUNCH_SPEC=()       # the children and after-death commands, as ptz_common.launcher reads them
LAUNCH_SIGNAL=''
LAUNCH_LOG_DIR=''

# ---- argument checks: one clear line and exit 2 ------------------------------------------------
launch_fail() { echo "$LAUNCH_NAME: $*" >&2; exit 2; }

# launch_need OPT NARGS: OPT must be followed by a value ("$#" of the caller's loop).
launch_need() { [[ "$2" -ge 2 ]] || launch_fail "$1 needs a value (see --help)"; }

launch_check_file() {   # OPT PATH
  [[ -f "$2" && -r "$2" ]] || launch_fail "$1: '$2' is not a readable file"
}
launch_check_seconds() {   # OPT VALUE: a duration >= 0
  [[ "$2" =~ ^[0-9]+([.][0-9]+)?$ ]] || launch_fail "$1 must be seconds >= 0 (got '$2')"
}
launch_check_uint() {   # OPT VALUE
  [[ "$2" =~ ^[0-9]+$ ]] || launch_fail "$1 must be an integer >= 0 (got '$2')"
}
launch_check_choice() {   # OPT VALUE CHOICE...
  local opt=$1 value=$2 c; shift 2
  for c in "$@"; do [[ "$value" == "$c" ]] && return 0; done
  local list="$*"
  launch_fail "$opt must be ${list// /, } (got '$value')"
}
launch_check_respawn() {   # OPT VALUE: sets LAUNCH_RESPAWN
  launch_check_uint "$1" "$2"
  (( 10#$2 <= 100 )) || launch_fail "$1 must be at most 100 restarts per node, got '$2'"
  LAUNCH_RESPAWN=$(( 10#$2 ))
}
launch_check_name() {   # OPT VALUE: one ROS name token (a camera id, a namespace)
  [[ "$2" =~ ^[A-Za-z][A-Za-z0-9_]*$ ]] \
    || launch_fail "$1 must be a ROS name (letters, digits, _; a letter first), got '$2'"
}

# launch_params_args ARRAY FILE...: append "--params-file FILE" per file to the named array.
launch_params_args() {
  local -n out=$1; shift
  local f
  for f in "$@"; do out+=(--params-file "$f"); done
}

# launch_exe PACKAGE EXE: the installed executable (exit 2 when the workspace is not built).
launch_exe() {
  local path="$LAUNCH_INSTALL/$1/lib/$1/$2"
  [[ -x "$path" ]] || launch_fail "$path is not installed; run scripts/bootstrap.sh"
  printf '%s\n' "$path"
}

# ---- children -------------------------------------------------------------------------------------
launch_init() {   # LOG_DIR
  LAUNCH_LOG_DIR=$1
  set +u
  # shellcheck disable=SC1091
  source "$LAUNCH_ROOT/scripts/env.sh" || launch_fail "scripts/env.sh failed; run scripts/bootstrap.sh"
  set -u
  mkdir -p "$LAUNCH_LOG_DIR" || launch_fail "cannot create the log dir '$LAUNCH_LOG_DIR'"
  LAUNCH_LOG_DIR="$(cd "$LAUNCH_LOG_DIR" && pwd)"
  echo "launcher $$" > "$LAUNCH_LOG_DIR/pids"
  trap 'LAUNCH_SIGNAL=INT' INT
  trap 'LAUNCH_SIGNAL=TERM' TERM
}

launch_start() {   # NAME CMD...
  local name=$1
  shift
  LAUNCH_SPEC+=(child "$name" "$#" "$@")
}

# launch_on_death NAME CMD...: when child NAME dies by itself (not when the launcher stops it),
# run CMD once, before a respawn or the stop of the others, its output appended to NAME's log
# and its outcome on the console. For what the dead process can no longer do itself: a driver's
# camera that ignores its own deadman gets a Stop.
launch_on_death() {   # NAME CMD...
  local name=$1 i
  shift
  for (( i = 0; i < ${#LAUNCH_SPEC[@]}; i += 3 + LAUNCH_SPEC[i + 2] )); do
    if [[ "${LAUNCH_SPEC[$i]}" == child && "${LAUNCH_SPEC[$i + 1]}" == "$name" ]]; then
      LAUNCH_SPEC+=(on_death "$name" "$#" "$@")
      return 0
    fi
  done
  launch_fail "launch_on_death: no child named $name"
}

# launch_supervise DURATION: exec the supervision (0 = no time limit); it starts the children.
launch_supervise() {
  local duration=${1:-0}
  if [[ -n "$LAUNCH_SIGNAL" ]]; then   # stopped before anything started
    echo "$LAUNCH_NAME: stopping (SIG$LAUNCH_SIGNAL)" >&2
    exit 0
  fi
  exec python3 -m ptz_common.launcher --name "$LAUNCH_NAME" --log-dir "$LAUNCH_LOG_DIR" \
    --duration "$duration" --respawn "$LAUNCH_RESPAWN" --respawn-delay-ms "$LAUNCH_RESPAWN_DELAY_MS" \
    --stop-timeout "$LAUNCH_STOP_TIMEOUT" --on-death-timeout "${LAUNCH_ON_DEATH_TIMEOUT:-10}" \
    < <(printf '%s\0' "${LAUNCH_SPEC[@]}")
}
