#!/usr/bin/env bash
# Start the live view (uav_coop_ros foxglove_bridge) on the current ROS domain: every topic
# of its team's namespace served over the Foxglove WebSocket protocol on localhost, to open
# in Foxglove (ws://localhost:PORT) with docs/viewers/uav_coop.foxglove.json. Beside a
# running mission, or a replay (ros2_ws/uavcoop.sh bag replay BAG); Ctrl-C stops it.
#   ros2_ws/start_foxglove.sh [--port PORT] [--team NAME] [-- ROS_ARGS...]
# --port: default 8765; 0 picks a free one (logged).
# Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE as for any ROS 2 node.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me=start_foxglove.sh
params=()
while [ $# -gt 0 ]; do
  case "$1" in
    --port) v="$(value_of $me "$1" "$@")"; need_port $me "$1" "$v"; params+=(-p "port:=$((10#$v))"); shift 2 ;;
    -h|--help) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --team) v="$(value_of $me "$1" "$@")"; need_name $me "$1" "$v"
            params+=(-r "__ns:=/$v" -r "/clock:=/$v/clock"); shift 2 ;;
    --sim-time) shift ;;  # it serves the time each message carries; accepted like the others'
    --) shift; break ;;
    *) echo "start_foxglove.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "${UAV_COOP_RUN_CHECKED:-}" ] || "$WS/setup.sh" --quiet  # run_mission.sh set it up already
# shellcheck disable=SC1091
source "$WS/env.sh"
exec "$WS/install/lib/uav_coop_ros/foxglove_bridge" --ros-args -r __node:=foxglove_bridge \
  ${params[@]+"${params[@]}"} "$@"
