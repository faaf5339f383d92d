#!/usr/bin/env bash
# The pip requirement arguments of the workspace, one per line, for one of the two bootstrap paths:
#   scripts/pip_args.sh wheels DIR            # no system ROS: requirements + the ROS 2 Jazzy wheels
#   scripts/pip_args.sh system NUMPY_VER DIR  # /opt/ros/jazzy: requirements, numpy held at the system's
# DIR receives the generated files. bootstrap.sh installs with these arguments, and
# tests/foundation/test_bootstrap.py runs pip's resolver on them against numpy 1.26 (Ubuntu 24.04).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in
  wheels)
    echo "-r"; echo "$ROOT/scripts/requirements.txt"
    echo "-r"; echo "$ROOT/scripts/requirements-ros-wheels.txt" ;;
  system)
    np="${2:?numpy version}"; dir="${3:?output directory}"
    mkdir -p "$dir"
    # The system's rclpy and message extensions are compiled against the system numpy; a newer
    # numpy in the venv would shadow it and break them, so the venv keeps the system's version.
    grep -v '^numpy==' "$ROOT/scripts/requirements.txt" > "$dir/requirements-system-ros.txt"
    echo "numpy==$np" > "$dir/constraints-system-ros.txt"
    echo "-r"; echo "$dir/requirements-system-ros.txt"
    echo "-c"; echo "$dir/constraints-system-ros.txt" ;;
  *)
    echo "usage: $0 wheels | system NUMPY_VERSION DIR" >&2; exit 2 ;;
esac
