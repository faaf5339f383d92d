#!/usr/bin/env bash
# The demo: bootstrap, then run a handful of base and complex scenarios end to end through the
# simulated ROS graph (scripts/launch_sim.sh: sim_node, one lea_node per camera, and gpa_node
# assigning their targets), each recorded to a bag, and print the metrics table beside the same
# scenarios in the fast simulator.
#   scripts/demo.sh [--scenarios base:0,base:1,base:2,complex:0,complex:1] [--out DIR] [--pooled]
# DIR (default out/demo-<date>-<time>) gets, per scenario, bag/ (MCAP, opens in Foxglove and
# ros2 bag), logs/, each camera's last image, mosaic.gif / mosaic.png (all cameras with boxes,
# LEA targets and the map, drawn from the bag) and topdown.png; and metrics.json / metrics.md.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
scenarios=base:0,base:1,base:2,complex:0,complex:1
out="$ROOT/out/demo-$(date +%Y%m%d-%H%M%S)"
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenarios) [[ $# -ge 2 ]] || { echo "demo: --scenarios needs a value" >&2; exit 2; }
                 scenarios="$2"; shift 2 ;;
    --out) [[ $# -ge 2 ]] || { echo "demo: --out needs a value" >&2; exit 2; }
           out="$2"; shift 2 ;;
    --pooled) extra+=(--pooled); shift ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
bash scripts/bootstrap.sh
set +u; source scripts/env.sh; set -u
# A private domain keeps the demo from hearing (or disturbing) other graphs on this machine.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( RANDOM % 100 + 1 ))}"
echo "demo: output folder $out" >&2
python scripts/graph_eval.py --scenarios "$scenarios" --out "$out" "${extra[@]}"
echo "demo: bags, logs, pictures and metrics.{json,md} in $out" >&2
