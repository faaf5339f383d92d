# Source this file (bash): `source scripts/env.sh` gives a shell with the workspace's venv,
# ROS 2 Jazzy, the built install/ space and localhost-only DDS discovery.
_ptz_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ ! -f "$_ptz_root/install/setup.bash" ]]; then
  echo "PTZ-HRL: workspace not built; run scripts/bootstrap.sh first" >&2
  return 1 2>/dev/null || exit 1
fi
if [[ -f /opt/ros/jazzy/setup.bash && -z "${PTZ_USE_WHEELS:-}" ]]; then
  source /opt/ros/jazzy/setup.bash
else
  # Wheels put the ROS resource index (share/ament_index) into the venv prefix itself.
  export AMENT_PREFIX_PATH="$_ptz_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
fi
source "$_ptz_root/.venv/bin/activate"
source "$_ptz_root/install/setup.bash"
# Discovery stays on this machine unless the user explicitly asks for more.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# A localhost graph gets Fast DDS shared memory big enough for camera images (the default 512 KiB
# segment drops fragments of 640x360 frames: scripts/fastdds_shm_localhost.xml says what was
# measured). Only for LOCALHOST discovery, whose UDP it keeps on 127.0.0.1, and only when no
# profile file is set already; PTZ_FASTDDS_SHM=0 keeps Fast DDS's own transports.
if [[ "$ROS_AUTOMATIC_DISCOVERY_RANGE" == LOCALHOST && "$RMW_IMPLEMENTATION" == rmw_fastrtps_cpp \
      && "${PTZ_FASTDDS_SHM:-1}" != 0 && -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" \
      && -z "${FASTDDS_DEFAULT_PROFILES_FILE:-}" ]]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_ptz_root/scripts/fastdds_shm_localhost.xml"
fi
export PTZ_ROOT="$_ptz_root"
unset _ptz_root
