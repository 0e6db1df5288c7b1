#!/usr/bin/env bash
# Start the recorder node (uav_coop_ros) on the current ROS domain: every topic of its
# team's namespace into a rosbag2 folder (MCAP storage, metadata.yaml, the sim time as log
# time). It ends by itself shortly after the mission's final status, or on Ctrl-C; the bag
# is closed whole either way. A mission whose nodes were started with --recorded waits for
# it, so the bag holds every message; started by hand beside a running mission, it records
# from when it joins.
#   ros2_ws/start_recorder.sh --bag DIR [--key-file F] [--team NAME] [--scenario NAME]
#                             [--seed N] [--planner NAME] [--drain SECONDS] [--dry-run]
#                             [-- ROS_ARGS...]
# --key-file: the mission's key; only its world's final status ends the recording.
# --dry-run: take every message but write none (what taking them costs; the bag is empty).
# Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE as for any ROS 2 node.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me=start_recorder.sh
bag="" params=()
while [ $# -gt 0 ]; do
  case "$1" in
    --bag) bag="$(value_of $me "$1" "$@")"; shift 2 ;;
    --key-file) v="$(value_of $me "$1" "$@")"; need_key_file $me "$v"; params+=(-p "key_file:=$(absolute "$v")"); shift 2 ;;
    --scenario) v="$(value_of $me "$1" "$@")"; params+=(-p "scenario:=$v"); shift 2 ;;
    --seed) v="$(value_of $me "$1" "$@")"; need_seed $me "$1" "$v"; params+=(-p "seed:=$v"); shift 2 ;;
    --planner) v="$(value_of $me "$1" "$@")"; params+=(-p "planner:=$v"); shift 2 ;;
    --dry-run) params+=(-p "dry_run:=true"); shift ;;
    --drain) v="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$v" 0; params+=(-p "drain_s:=$(as_double "$v")"); shift 2 ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --team) v="$(value_of $me "$1" "$@")"; need_name $me "$1" "$v"
            params+=(-r "__ns:=/$v" -r "/clock:=/$v/clock"); shift 2 ;;
    --sim-time) shift ;;  # the recorder reads the time each message carries; accepted like the others'
    --) shift; break ;;
    *) echo "start_recorder.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$bag" ] || { echo "start_recorder.sh: --bag DIR is required (see --help)" >&2; exit 2; }
[ -n "${UAV_COOP_RUN_CHECKED:-}" ] || "$WS/setup.sh" --quiet  # run_mission.sh set it up already
# shellcheck disable=SC1091
source "$WS/env.sh"
uavcoop bag check-target "$bag" || exit 2
bag="$(absolute "$bag")"
exec "$WS/install/lib/uav_coop_ros/recorder" --ros-args -r __node:=recorder -p "bag:=$bag" \
  ${params[@]+"${params[@]}"} "$@"
