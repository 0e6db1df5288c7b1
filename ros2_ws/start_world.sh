#!/usr/bin/env bash
# Start the world node (world_sim) on the current ROS domain; usable alone, e.g. on another
# host of the same domain as the UAVs.
#   ros2_ws/start_world.sh [--scenario FILE|NAME] [--out DIR] [--seed N] [--deadline S]
#                          [--max-missed N] [--startup-timeout S] [--pace SECONDS] [--stay-up] [--key-file F]
#                          [--team NAME] [--sim-time] [-- ROS_ARGS...]
# --pace: at least this many wall seconds per step (watch it live); --stay-up: keep the
# world and its latched topics up after the mission, until Ctrl-C.
# Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE as for any ROS 2 node.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me=start_world.sh
scenario=default out="" params=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$(value_of $me "$1" "$@")"; shift 2 ;;
    --out) out="$(value_of $me "$1" "$@")"; shift 2 ;;
    --seed) v="$(value_of $me "$1" "$@")"; need_seed $me "$1" "$v"; params+=(-p "seed:=$v"); shift 2 ;;
    --deadline) v="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$v" 0.001
                params+=(-p "step_deadline_s:=$(as_double "$v")"); shift 2 ;;  # a double parameter
    --max-missed) v="$(value_of $me "$1" "$@")"; need_count $me "$1" "$v"; params+=(-p "max_missed:=$v"); shift 2 ;;
    --startup-timeout) v="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$v" 0.1
                       params+=(-p "startup_timeout_s:=$(as_double "$v")"); shift 2 ;;  # wait for every UAV this long
    --stay-up) params+=(-p "stay_up:=true"); shift ;;
    --key-file) v="$(value_of $me "$1" "$@")"; need_key_file $me "$v"; params+=(-p "key_file:=$(absolute "$v")"); shift 2 ;;
    --pace) v="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$v" 0
            params+=(-p "pace_s:=$(as_double "$v")"); shift 2 ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --team) v="$(value_of $me "$1" "$@")"; need_name $me "$1" "$v"
            params+=(-r "__ns:=/$v" -r "/clock:=/$v/clock"); shift 2 ;;  # the team's own clock too
    --sim-time) params+=(-p "use_sim_time:=true"); shift ;;
    --recorded) params+=(-p "recorded:=true"); shift ;;  # wait for the recorder (run_mission.sh --record)
    --) shift; break ;;
    *) echo "start_world.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "${UAV_COOP_RUN_CHECKED:-}" ] || "$WS/setup.sh" --quiet  # run_mission.sh set it up already
# shellcheck disable=SC1091
source "$WS/env.sh"
# A file name is made absolute: the node may run from another folder.
if [ -e "$scenario" ]; then scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"; fi
if [ -n "$out" ]; then mkdir -p "$out"; out="$(cd "$out" && pwd)"; params+=(-p "out_dir:=$out"); fi
exec "$WS/install/lib/world_sim/world_node" --ros-args -r __node:=world_sim -p "scenario:=$scenario" \
  ${params[@]+"${params[@]}"} "$@"
