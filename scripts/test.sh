#!/usr/bin/env bash
# The test command: bootstrap the workspace (venv, ROS 2 Jazzy, colcon build), then run pytest.
#   scripts/test.sh                # everything
#   scripts/test.sh tests/sim -k x # extra arguments go to pytest
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/bootstrap.sh || exit 1
set +u
source scripts/env.sh || exit 1
set -u
python -m pytest "$@"
rc=$?
if [[ $rc -eq 5 ]]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit $rc
