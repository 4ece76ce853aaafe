# Source me (bash): runtime environment of the ROS 2 workspace built by scripts/build-ros.sh.
#   VENV=.venv source scripts/ros-env.sh
# Sets AMENT_PREFIX_PATH, LD_LIBRARY_PATH (venv lib + workspace libs, needed for the custom
# interfaces' type support), PYTHONPATH (via install/setup.bash), PATH (with
# install/wear_reducer/lib/wear_reducer: the package's executables, where `ros2 run` looks
# for them, so that `sim_node`, `recorder_node`, ... run as commands) and
# RMW_IMPLEMENTATION=rmw_fastrtps_cpp. Does not enable `set -e`/`set -u` in the caller.
__ros_env_root=$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)
__ros_env_venv=${VENV:-.venv}
case "$__ros_env_venv" in /*) ;; *) __ros_env_venv="$__ros_env_root/$__ros_env_venv" ;; esac
if [ ! -f "$__ros_env_root/ros_ws/install/setup.bash" ]; then
  echo "ros-env: $__ros_env_root/ros_ws/install/setup.bash missing: run scripts/build-ros.sh first" >&2
  unset __ros_env_root __ros_env_venv
  return 1 2>/dev/null || exit 1
fi
export AMENT_PREFIX_PATH="$__ros_env_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export LD_LIBRARY_PATH="$__ros_env_venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$__ros_env_venv/bin:$PATH"
# colcon's setup scripts read unset variables: relax nounset while sourcing.
case $- in *u*) __ros_env_u=1; set +u ;; *) __ros_env_u=0 ;; esac
# shellcheck disable=SC1091
COLCON_TRACE= . "$__ros_env_root/ros_ws/install/setup.bash"
[ "$__ros_env_u" = 1 ] && set -u
# colcon's hooks put only <prefix>/bin on PATH; ament_python executables live in lib/<package>.
if [ -d "$__ros_env_root/ros_ws/install/wear_reducer/lib/wear_reducer" ]; then
  case ":$PATH:" in
    *":$__ros_env_root/ros_ws/install/wear_reducer/lib/wear_reducer:"*) ;;
    *) export PATH="$__ros_env_root/ros_ws/install/wear_reducer/lib/wear_reducer:$PATH" ;;
  esac
fi
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# Fast DDS profile of the twin (64 MB shared-memory segment, 50 ms heartbeat; see the file):
# kept when the caller has chosen a profile of its own.
: "${FASTRTPS_DEFAULT_PROFILES_FILE:=$__ros_env_root/ros_ws/src/wear_reducer/config/fastdds.xml}"
export FASTRTPS_DEFAULT_PROFILES_FILE
export ROS_VENV="$__ros_env_venv"
unset __ros_env_root __ros_env_venv __ros_env_u
