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
# Two workers: most tests wait on processes, DDS discovery or pip rather than on the CPU, so two
# share a 2-core machine. loadgroup with tests/conftest.py's groups keeps a file's tests, and its
# module fixtures, on one worker, and runs the tests that start a whole node graph one after the
# other (two graphs at once starve each other's nodes); --no-loadscope-reorder keeps the
# collection order, in which tests/conftest.py puts the files with slow tests first (xdist would
# otherwise order them by their number of tests).
# PTZ_TEST_WORKERS=0: one process (for -s); an -n in the arguments wins (pytest takes the last).
# --durations: the log names the slowest tests (the suite is meant to stay under 15 minutes).
python -m pytest -n "${PTZ_TEST_WORKERS:-2}" --dist loadgroup --no-loadscope-reorder --durations=25 "$@"
rc=$?
if [[ $rc -eq 5 ]]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit $rc
