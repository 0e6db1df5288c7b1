#!/usr/bin/env bash
# Start one UAV node (uav_agent) on the current ROS domain; usable alone, e.g. on its own host.
#   ros2_ws/start_uav.sh ID [--scenario FILE|NAME] [--planner NAME] [--option KEY=VALUE ...]
#                           [--teammates naive|olfo] [--publish-every N] [--seed N] [--key-file F]
#                           [--team NAME] [--sim-time] [-- ROS_ARGS...]
# The scenario must be the world's (the UAV reads only its public part).
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
me=start_uav.sh
if [ $# -lt 1 ] || [ "$1" = -h ] || [ "$1" = --help ]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'; [ $# -ge 1 ] && exit 0 || exit 2
fi
id="$1"; shift
case "$id" in ''|*[!0-9]*) echo "$me: ID must be a UAV index (0, 1, ...), got '$id'" >&2; exit 2 ;; esac
# The options and the start are start_uavs.sh's (one ID: one process, one node uav<ID>).
START_UAVS_AS=$me exec "$WS/start_uavs.sh" "$id" "$@"
