# Shared code of the shell launchers (launch_sim.sh, launch_lcu.sh, launch_gcu.sh); sourced by
# them, never run. A launcher sets LAUNCH_NAME, checks its options with the launch_check_*
# functions (each failure: one line "<launcher>: ..." on stderr and exit status 2), then
#
#   launch_init LOG_DIR           # env.sh, the log dir, the signal traps
#   launch_start NAME CMD...      # a child; its stdout+stderr in LOG_DIR/NAME.log
#   launch_on_death NAME CMD...   # run CMD once whenever child NAME dies by itself
#   launch_supervise DURATION     # returns the launcher's exit status (see below)
#
# LAUNCH_RESPAWN (a launcher's --respawn N, default 0): a child that exits by itself is started
# again, with the same command and log (appended), up to N times per child, after a backoff of
# LAUNCH_RESPAWN_DELAY_MS (default 500 ms) doubling at each restart of that child, at most 5 s; the
# console gets one "respawning" line per restart, and "pids" a new "NAME PID" line (the last
# line of a name is its current process). Once a child has used its N restarts, its next exit
# stops everything as without --respawn.
#
# Children run in their own process groups, so a Ctrl-C at the terminal reaches the launcher
# only and every node gets exactly one SIGINT, from the launcher. LOG_DIR/pids lists
# "NAME PID" per line: first "launcher PID", the launcher itself (SIGINT or SIGTERM to it stops
# everything, as Ctrl-C does), then one line per child. Stopping (Ctrl-C, SIGTERM, --duration
# over, a node died): see launch_stop; LAUNCH_STOP_TIMEOUT (default 10 s) is how long each child
# gets after its SIGINT.
#
# The launcher's console (stderr) gets, besides its own "<launcher>: ..." lines, each node's
# first ERROR line and every FATAL line of its log (ROS's console format, "[ERROR] [stamp]
# [node]: ..."), as "NAME: LINE"; a node that dies also gets its last log line there (the
# one-line "error: ..." of bad parameters, or a traceback's last line). The rest stays in the log.
# Exit status of launch_supervise: 0 when the run ended by signal or duration and every child
# exited cleanly after its SIGINT (status 0, or 130); 1 when a node died by itself, or a child
# needed SIGTERM / SIGKILL or crashed on the way down.

LAUNCH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LAUNCH_INSTALL="$LAUNCH_ROOT/install"
LAUNCH_STOP_TIMEOUT="${LAUNCH_STOP_TIMEOUT:-10}"
LAUNCH_RESPAWN="${LAUNCH_RESPAWN:-0}"
LAUNCH_RESPAWN_DELAY_MS="${LAUNCH_RESPAWN_DELAY_MS:-500}"
LAUNCH_NAMES=()
LAUNCH_PIDS=()
LAUNCH_CMDS=()        # per child: its command, shell-quoted (printf %q), for a respawn
LAUNCH_RESPAWNS=()    # per child: how often it was started again
LAUNCH_ON_DEATH=()    # per child: launch_on_death's command, shell-quoted, or unset
LAUNCH_LOG_FDS=()     # per child: the launcher's read end of its log ...
LAUNCH_LOG_PART=()    # ... the unfinished line read so far ...
LAUNCH_LOG_LAST=()    # ... its last line ...
LAUNCH_LOG_ERROR=()   # ... 1 once its first ERROR line was copied to the console ...
LAUNCH_LOG_ECHO=()    # ... and the line the console got last
declare -A LAUNCH_STATUS=()
LAUNCH_SIGNAL=''
LAUNCH_LOG_DIR=''
LAUNCH_DIED=''
LAUNCH_NOW=0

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
  exec {LAUNCH_SLEEP_FD}<> <(:)
  trap '_launch_on_exit' EXIT
  trap 'LAUNCH_SIGNAL=INT' INT
  trap 'LAUNCH_SIGNAL=TERM' TERM
}

launch_start() {   # NAME CMD...
  local name=$1; shift
  local log="$LAUNCH_LOG_DIR/$name.log" fd
  # The log exists before the child does, so the launcher reads it from its first byte.
  : > "$log" || launch_fail "cannot write $log"
  exec {fd}< "$log"
  LAUNCH_LOG_FDS+=("$fd")
  LAUNCH_LOG_PART+=('')
  LAUNCH_LOG_LAST+=('')
  LAUNCH_LOG_ERROR+=('')
  LAUNCH_LOG_ECHO+=('')
  LAUNCH_NAMES+=("$name")
  LAUNCH_CMDS+=("$(printf '%q ' "$@")")
  LAUNCH_RESPAWNS+=(0)
  LAUNCH_PIDS+=('')
  _launch_spawn $(( ${#LAUNCH_NAMES[@]} - 1 ))
}

# Start child INDEX (again) from its recorded command, its output appended to its log.
_launch_spawn() {   # INDEX
  local i=$1 name=${LAUNCH_NAMES[$1]}
  local -a cmd
  eval "cmd=(${LAUNCH_CMDS[$i]})"
  # Monitor mode gives the child its own process group (no terminal SIGINT, no inherited
  # "ignore SIGINT" of background jobs); env resets INT/TERM in case this launcher itself was
  # started with them ignored. The subshell closes the launcher's own descriptors (its sleep
  # pipe, its read ends of the logs) and execs, so the child keeps the pid $! names.
  set -m
  (
    for LAUNCH_FD in "${LAUNCH_LOG_FDS[@]}"; do exec {LAUNCH_FD}<&-; done
    exec env --default-signal=INT,TERM "${cmd[@]}"
  ) >> "$LAUNCH_LOG_DIR/$name.log" 2>&1 < /dev/null {LAUNCH_SLEEP_FD}<&- &
  local pid=$!
  set +m
  LAUNCH_PIDS[$i]=$pid
  unset "LAUNCH_STATUS[$i]"
  echo "$name $pid" >> "$LAUNCH_LOG_DIR/pids"
}

# launch_on_death NAME CMD...: when child NAME dies by itself (not when the launcher stops it),
# run CMD once, before a respawn or the stop of the others, at most LAUNCH_ON_DEATH_TIMEOUT s
# (10), its output appended to NAME's log and its outcome on the console. For what the dead
# process can no longer do itself: a driver's camera that ignores its own deadman gets a Stop.
launch_on_death() {   # NAME CMD...
  local name=$1 i
  shift
  for i in "${!LAUNCH_NAMES[@]}"; do
    if [[ "${LAUNCH_NAMES[$i]}" == "$name" ]]; then
      LAUNCH_ON_DEATH[$i]="$(printf '%q ' "$@")"
      return 0
    fi
  done
  launch_fail "launch_on_death: no child named $name"
}

_launch_after_death() {   # INDEX
  local i=$1 name=${LAUNCH_NAMES[$1]} rc
  [[ -n "${LAUNCH_ON_DEATH[$i]:-}" ]] || return 0
  local -a cmd
  eval "cmd=(${LAUNCH_ON_DEATH[$i]})"
  echo "$LAUNCH_NAME: $name died: running its after-death command" >&2
  timeout -s KILL "${LAUNCH_ON_DEATH_TIMEOUT:-10}" env --default-signal=INT,TERM "${cmd[@]}" \
    >> "$LAUNCH_LOG_DIR/$name.log" 2>&1 < /dev/null {LAUNCH_SLEEP_FD}<&- && rc=0 || rc=$?
  echo "$LAUNCH_NAME: $name's after-death command $(_launch_describe "$rc")" >&2
}

# Child INDEX exited by itself: start it again after its backoff if it has restarts left (0),
# else 1. The backoff sleeps in short steps, scanning logs, and gives up on INT/TERM.
_launch_respawn() {   # INDEX
  local i=$1 k=${LAUNCH_RESPAWNS[$1]} name=${LAUNCH_NAMES[$1]}
  (( k < LAUNCH_RESPAWN )) || return 1
  local ms=$(( 10#$LAUNCH_RESPAWN_DELAY_MS << (k < 10 ? k : 10) )) deadline
  (( ms > 5000 )) && ms=5000
  local frac
  printf -v frac '%03d' $(( ms % 1000 ))
  _launch_show_last "$i"
  echo "$LAUNCH_NAME: $name $(_launch_describe "${LAUNCH_STATUS[$i]}"); respawning in $(( ms / 1000 )).$frac s ($(( k + 1 )) of $LAUNCH_RESPAWN)" >&2
  _launch_now
  deadline=$(( LAUNCH_NOW + ms * 1000000 ))
  while (( LAUNCH_NOW < deadline )); do
    [[ -n "$LAUNCH_SIGNAL" ]] && return 0      # stopping anyway: launch_supervise sees it
    _launch_scan_logs
    _launch_sleep 0.05
    _launch_now
  done
  LAUNCH_RESPAWNS[$i]=$(( k + 1 ))
  _launch_spawn "$i"
  return 0
}

# Copy what the user must see from the children's logs to the console (see the top): read each
# log's new complete lines. Builtins only, like the loops that call it. FINAL (after the children
# exited) also takes a last line that has no newline.
_launch_scan_logs() {   # [final]
  local i k line text
  for i in "${!LAUNCH_LOG_FDS[@]}"; do
    # At most 2000 lines per log and call: a flooding node cannot hold up the supervision.
    for (( k = 0; k < 2000; k++ )); do
      if IFS= read -r -u "${LAUNCH_LOG_FDS[$i]}" line; then
        _launch_log_line "$i" "${LAUNCH_LOG_PART[$i]}$line"
        LAUNCH_LOG_PART[$i]=''
      else   # the end for now: read took an unfinished line, kept until the rest arrives
        LAUNCH_LOG_PART[$i]+=$line
        break
      fi
    done
    if [[ "${1:-}" == final && -n "${LAUNCH_LOG_PART[$i]}" ]]; then
      text=${LAUNCH_LOG_PART[$i]}
      LAUNCH_LOG_PART[$i]=''
      _launch_log_line "$i" "$text"
    fi
  done
}

_launch_log_line() {   # INDEX LINE
  local i=$1 line=${2%$'\r'} tag
  [[ -n "${line//[[:space:]]/}" ]] || return 0
  LAUNCH_LOG_LAST[$i]=$line
  tag=${line#$'\e'\[*m}        # a colourised line starts with an escape sequence
  if [[ "$tag" == '[ERROR]'* && -z "${LAUNCH_LOG_ERROR[$i]}" ]]; then
    LAUNCH_LOG_ERROR[$i]=1
    _launch_echo "$i" "$line"
  elif [[ "$tag" == '[FATAL]'* ]]; then
    _launch_echo "$i" "$line"
  fi
}

_launch_echo() {   # INDEX LINE
  echo "${LAUNCH_NAMES[$1]}: $2" >&2
  LAUNCH_LOG_ECHO[$1]=$2
}

# A child that ended badly: its last log line too, unless the console has just had it.
_launch_show_last() {   # INDEX
  local i=$1
  _launch_scan_logs final
  if [[ -n "${LAUNCH_LOG_LAST[$i]}" && "${LAUNCH_LOG_LAST[$i]}" != "${LAUNCH_LOG_ECHO[$i]}" ]]; then
    _launch_echo "$i" "${LAUNCH_LOG_LAST[$i]}"
  fi
}

_launch_alive() { kill -0 "$1" 2> /dev/null; }

# The exit status of a child that has exited (bash keeps it after reaping).
_launch_reap() {   # INDEX
  local i=$1 pid=${LAUNCH_PIDS[$1]} rc
  [[ -n "${LAUNCH_STATUS[$i]:-}" ]] && return 0
  wait "$pid" 2> /dev/null && rc=0 || rc=$?
  LAUNCH_STATUS[$i]=$rc
}

_launch_describe() {   # STATUS
  local rc=$1
  if (( rc > 128 )); then
    local sig
    sig=$(kill -l $(( rc - 128 )) 2> /dev/null || echo $(( rc - 128 )))
    echo "was killed by SIG$sig (status $rc)"
  else
    echo "exited with status $rc"
  fi
}

# The launcher's loops fork nothing: no `sleep` child, no `$(date)`. With a `sleep &` and
# `wait`, bash 5.2 can lose the sleep's exit status when a trapped SIGTERM interrupts the
# `wait`; the next `wait` on it then blocks in wait4() for ever, with the nodes still running
# (seen when SIGTERM went to the launcher's whole process group, its sleep included: the
# launcher never printed "stopping" and was killed after 60 s). `read -t` on a pipe that never
# delivers (this shell holds its write end) sleeps instead; a signal is acted on when it returns.
_launch_sleep() {   # S
  read -r -t "$1" -u "$LAUNCH_SLEEP_FD" _ 2> /dev/null || true
}

_launch_now() {   # LAUNCH_NOW: ns since the epoch, from bash itself (digits only: any locale)
  LAUNCH_NOW=$(( 10#${EPOCHREALTIME//[!0-9]/} * 1000 ))
}

# Stop every child still running, one at a time in reverse start order (LEAs before the
# planner, the simulator or driver last): SIGINT to its group, LAUNCH_STOP_TIMEOUT s to exit,
# then SIGTERM and 5 s more, then SIGKILL. One at a time because Fast DDS 2.14 can hang a
# participant that is being destroyed while it hears other participants' endpoints go away
# (rmw_fastrtps destroy_participant -> DomainParticipant::set_listener waiting, without a
# timeout, for a discovery callback stuck on a lock), as when a whole graph stops at once. A
# second Ctrl-C / SIGTERM kills whatever is left at once. Prints one line per child that did
# not stop cleanly and returns 1 if there was one.
launch_stop() {
  local i pid bad=0 n=${#LAUNCH_PIDS[@]}
  declare -A how=()
  trap 'LAUNCH_SIGNAL=FORCE' INT TERM
  for (( i = n - 1; i >= 0; i-- )); do
    pid=${LAUNCH_PIDS[$i]}
    _launch_alive "$pid" || continue
    local sig wait_s
    for sig in INT TERM KILL; do
      [[ "$LAUNCH_SIGNAL" == FORCE ]] && sig=KILL
      kill "-$sig" -- "-$pid" 2> /dev/null || kill "-$sig" "$pid" 2> /dev/null || true
      [[ $sig != INT ]] && how[$i]=$sig
      case $sig in INT) wait_s=$LAUNCH_STOP_TIMEOUT ;; TERM) wait_s=5 ;; KILL) wait_s=5 ;; esac
      _launch_wait_gone "$pid" "$wait_s" && break
      [[ $sig == KILL ]] && break
    done
  done
  for (( i = 0; i < n; i++ )); do
    _launch_reap "$i"
    kill -KILL -- "-${LAUNCH_PIDS[$i]}" 2> /dev/null || true   # anything left in its group
  done
  _launch_scan_logs final
  for (( i = 0; i < n; i++ )); do
    local name=${LAUNCH_NAMES[$i]} rc=${LAUNCH_STATUS[$i]}
    [[ "$i" == "$LAUNCH_DIED" ]] && continue   # reported already
    if [[ -n "${how[$i]:-}" ]]; then
      echo "$LAUNCH_NAME: $name did not stop within ${LAUNCH_STOP_TIMEOUT} s of SIGINT; stopped by SIG${how[$i]} (see $LAUNCH_LOG_DIR/$name.log)" >&2
      bad=1
    elif [[ "$rc" != 0 && "$rc" != 130 ]]; then
      _launch_show_last "$i"
      echo "$LAUNCH_NAME: $name $(_launch_describe "$rc") while stopping (see $LAUNCH_LOG_DIR/$name.log)" >&2
      bad=1
    fi
  done
  LAUNCH_PIDS_STOPPED=1
  return $bad
}

_launch_wait_gone() {   # PID SECONDS: 0 once PID has exited, 1 after SECONDS (or on FORCE)
  local pid=$1 deadline
  _launch_now
  deadline=$(( LAUNCH_NOW + ${2%.*} * 1000000000 ))
  while _launch_alive "$pid"; do
    [[ "$LAUNCH_SIGNAL" == FORCE ]] && return 1
    _launch_now
    (( LAUNCH_NOW >= deadline )) && return 1
    _launch_scan_logs
    _launch_sleep 0.05
  done
  return 0
}

# launch_supervise DURATION: wait until a child exits (status 1), DURATION s passed (0 = no
# limit) or INT/TERM arrived; then stop everything. Returns the launcher's exit status.
launch_supervise() {
  local duration=${1:-0} end=0 i
  if [[ "$duration" =~ ^0*([0-9]*)(\.([0-9]*))?$ ]]; then   # whole and fractional seconds -> ns
    local frac="${BASH_REMATCH[3]}000000000"
    local ns=$(( 10#0${BASH_REMATCH[1]} * 1000000000 + 10#${frac:0:9} ))
    _launch_now
    (( ns > 0 )) && end=$(( LAUNCH_NOW + ns ))
  fi
  local why=''
  while [[ -z "$why" ]]; do
    [[ -n "$LAUNCH_SIGNAL" ]] && { why="SIG$LAUNCH_SIGNAL"; break; }
    for i in "${!LAUNCH_PIDS[@]}"; do
      if ! _launch_alive "${LAUNCH_PIDS[$i]}"; then
        _launch_reap "$i"
        _launch_after_death "$i"
        _launch_respawn "$i" && continue
        LAUNCH_DIED=$i
        why=died
        break
      fi
    done
    [[ -n "$why" ]] && break
    _launch_scan_logs
    _launch_now
    if (( end > 0 && LAUNCH_NOW >= end )); then why=duration; break; fi
    _launch_sleep 0.2
  done
  local rc=0
  if [[ "$why" == died ]]; then
    _launch_show_last "$LAUNCH_DIED"
    echo "$LAUNCH_NAME: ${LAUNCH_NAMES[$LAUNCH_DIED]} $(_launch_describe "${LAUNCH_STATUS[$LAUNCH_DIED]}") (see $LAUNCH_LOG_DIR/${LAUNCH_NAMES[$LAUNCH_DIED]}.log); stopping the others" >&2
    rc=1
  else
    echo "$LAUNCH_NAME: stopping ($why)" >&2
  fi
  launch_stop || rc=1
  (( rc == 0 )) && echo "$LAUNCH_NAME: every node stopped cleanly" >&2
  return $rc
}

# Whatever ends the script (an error, exit from a check), no child outlives it.
_launch_on_exit() {
  local rc=$?
  trap - EXIT
  if [[ -z "${LAUNCH_PIDS_STOPPED:-}" && ${#LAUNCH_PIDS[@]} -gt 0 ]]; then
    LAUNCH_STOP_TIMEOUT=5 launch_stop > /dev/null 2>&1 || true
  fi
  exit "$rc"
}
