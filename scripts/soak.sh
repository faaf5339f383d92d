#!/usr/bin/env bash
# The soak: the simulated graph with the planner, episodes in a loop, everything recorded, for
# N minutes; then the checks (every published message in the bag, memory flat after warm-up, no
# queue growing, no node died) as JSON. See scripts/soak.py for the options and the checks.
#   scripts/soak.sh --minutes 10 [--scenario demo] [--out DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
if [[ "${1:-}" == -h || "${1:-}" == --help ]]; then
  sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; exit 0
fi
bash scripts/bootstrap.sh >&2
set +u; source scripts/env.sh; set -u
# A private domain keeps the soak from hearing (or disturbing) other graphs on this machine.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( RANDOM % 100 + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
exec python scripts/soak.py "$@"
