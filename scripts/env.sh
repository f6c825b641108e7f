# Source this file to use the workspace built by scripts/setup.sh:
#   source scripts/env.sh
# It activates .venv, sources the colcon install space and keeps DDS on this machine.
_mm_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export VIRTUAL_ENV="$_mm_root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck disable=SC1091
[ -f "$_mm_root/install/setup.bash" ] && source "$_mm_root/install/setup.bash"
# The package's executables (what `ros2 run mission_manager <name>` starts) on PATH too.
export PATH="$_mm_root/install/mission_manager/lib/mission_manager:$PATH"
# No multicast: peers on 127.0.0.1 and shared memory only. Widen on a real fleet (README).
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
# A domain of this shell's own, so parallel runs do not see each other (0..101 are valid
# with Fast DDS's default ports; 1..99 avoids the default domain 0).
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( ($$ % 99) + 1 ))}
export ROS_HOME=${ROS_HOME:-"$_mm_root/log/ros"}
unset _mm_root
