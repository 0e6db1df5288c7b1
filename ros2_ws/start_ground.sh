#!/usr/bin/env bash
# Start the ground station node (ground_planner) on the current ROS domain; usable alone,
# e.g. on its own host. The scenario must be the world's and have a ground: section (the
# radio repeater) or a transit: section (the Pareto reference paths), or both.
#   ros2_ws/start_ground.sh [--scenario FILE|NAME] [--key-file F] [--team NAME] [--sim-time]
#                           [-- ROS_ARGS...]
# Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE as for any ROS 2 node.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me=start_ground.sh
scenario=default params=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$(value_of $me "$1" "$@")"; shift 2 ;;
    --key-file) v="$(value_of $me "$1" "$@")"; need_key_file $me "$v"; params+=(-p "key_file:=$(absolute "$v")"); shift 2 ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --team) v="$(value_of $me "$1" "$@")"; need_name $me "$1" "$v"
            params+=(-r "__ns:=/$v" -r "/clock:=/$v/clock"); shift 2 ;;  # the team's own clock too
    --sim-time) params+=(-p "use_sim_time:=true"); shift ;;
    --recorded) params+=(-p "recorded:=true"); shift ;;  # wait for the recorder (run_mission.sh --record)
    --) shift; break ;;
    *) echo "start_ground.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "${UAV_COOP_RUN_CHECKED:-}" ] || "$WS/setup.sh" --quiet  # run_mission.sh set it up already
# shellcheck disable=SC1091
source "$WS/env.sh"
if [ -e "$scenario" ]; then scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"; fi
exec "$WS/install/lib/ground_planner/ground_node" --ros-args -r __node:=ground -p "scenario:=$scenario" \
  ${params[@]+"${params[@]}"} "$@"
