# Source this file in a shell (bash or zsh) to use the workspace by hand:
#   source ros2_ws/env.sh
#   uavcoop run default --out out/default
# It activates ros2_ws/.venv (run ros2_ws/setup.sh first), sources the colcon install
# (ros2_ws/install: the interface packages and the nodes) and puts the packages' console
# scripts on PATH: setup.cfg installs them into lib/<package>, where ROS 2 looks for them.
_uav_coop_ws="$(cd "$(dirname "${BASH_SOURCE[0]:-${(%):-%x}}")" && pwd)"
if [ ! -x "$_uav_coop_ws/.venv/bin/python" ]; then
  echo "env.sh: $_uav_coop_ws/.venv is missing; run ros2_ws/setup.sh first" >&2
else
  # shellcheck disable=SC1091
  . "$_uav_coop_ws/.venv/bin/activate"
  # Where run_mission.sh and the start scripts are: `uavcoop montecarlo --transport ros` uses it.
  export UAV_COOP_WS="$_uav_coop_ws"
  # Fast DDS's discovery timing for missions that start many processes at once (see the file).
  export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_uav_coop_ws/fastdds.xml}"
  for _uav_coop_dir in "$_uav_coop_ws"/.venv/lib/*/; do
    case "$_uav_coop_dir" in */python3*/) continue ;; esac
    case ":$PATH:" in *":${_uav_coop_dir%/}:"*) ;; *) PATH="${_uav_coop_dir%/}:$PATH" ;; esac
  done
  export PATH
  # colcon's setup scripts read unset variables: lift `set -u` for them, then restore it.
  case $- in *u*) _uav_coop_nounset=1; set +u ;; *) _uav_coop_nounset=0 ;; esac
  if [ -n "${ZSH_VERSION:-}" ] && [ -f "$_uav_coop_ws/install/setup.zsh" ]; then
    # shellcheck disable=SC1091
    . "$_uav_coop_ws/install/setup.zsh"
  elif [ -f "$_uav_coop_ws/install/setup.bash" ]; then
    # shellcheck disable=SC1091
    . "$_uav_coop_ws/install/setup.bash"
  fi
  [ "$_uav_coop_nounset" = 1 ] && set -u
  # colcon's setup names only the workspace; the ROS packages themselves live in the venv.
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$VIRTUAL_ENV" ;; esac
fi
unset _uav_coop_ws _uav_coop_dir _uav_coop_nounset
