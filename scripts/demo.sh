#!/usr/bin/env bash
# The demo: bootstrap, then run the simulated graph (scripts/launch_sim.sh: sim_node, one
# lea_node per camera and the planner gpa_node assigning their targets) and watch it: live
# ACR / VERA, a JSON summary and each camera's last image.
#   scripts/demo.sh [--duration 60] [--scenario demo] [--policy trained|rule|noop] [--out out/demo]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
duration=60 scenario=demo policy=trained out="$ROOT/out/demo"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --policy) policy="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$duration" =~ ^[0-9]+$ && "$duration" -gt 0 ]] || { echo "demo: --duration must be whole seconds > 0" >&2; exit 2; }
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
# A private domain keeps the demo from hearing (or disturbing) other graphs on this machine.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( RANDOM % 100 + 1 ))}"
# SIGTERM stops the launcher (a background job of a script ignores SIGINT): it stops every node.
bash scripts/launch_sim.sh --scenario "$scenario" --policy "$policy" \
  --duration $(( duration + 30 )) --log-dir "$out/logs" &
graph=$!
python scripts/demo_monitor.py --duration "$duration" --out "$out" &
monitor=$!
trap 'kill -TERM $graph $monitor 2>/dev/null; wait 2>/dev/null || true' EXIT
set +e
wait -n $graph $monitor
first=$?
set -e
if kill -0 $monitor 2>/dev/null; then
  echo "demo: the node graph stopped early (logs in $out/logs):" >&2
  tail -n 3 "$out"/logs/*.log >&2
  exit 1
fi
[[ $first == 0 ]] || exit $first
echo "demo: pictures and summary.json in $out"
