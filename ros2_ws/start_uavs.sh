#!/usr/bin/env bash
# Start UAV nodes (uav_agent) on the current ROS domain, all in this one process on one
# executor: IDS is 0-7, 0,2,5 or 0-3,8 (one ID: the same as start_uav.sh ID).
#   ros2_ws/start_uavs.sh IDS [--scenario FILE|NAME] [--planner NAME] [--option KEY=VALUE ...]
#                             [--teammates naive|olfo] [--publish-every N] [--seed N] [--key-file F]
#                             [--team NAME] [--sim-time] [-- ROS_ARGS...]
# The scenario must be the world's (each UAV reads only its public part).
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me="${START_UAVS_AS:-start_uavs.sh}"  # start_uav.sh runs this script under its own name
if [ $# -lt 1 ] || [ "$1" = -h ] || [ "$1" = --help ]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; [ $# -ge 1 ] && exit 0 || exit 2
fi
spec="$1"; shift
ids=()  # IDS expanded: ascending, each once
if [[ ! "$spec" =~ ^[0-9]+(-[0-9]+)?(,[0-9]+(-[0-9]+)?)*$ ]]; then
  echo "$me: IDS must look like 0, 0-7 or 0,2,5, got '$spec'" >&2; exit 2
fi
IFS=, read -r -a parts <<< "$spec"
for part in "${parts[@]}"; do
  lo="${part%-*}"; hi="${part#*-}"
  if [ "${#hi}" -gt 5 ]; then echo "$me: ID $hi is not a UAV index of any scenario" >&2; exit 2; fi
  if [ "$((10#$hi))" -lt "$((10#$lo))" ]; then echo "$me: the range '$part' runs backwards" >&2; exit 2; fi
  for ((i = 10#$lo; i <= 10#$hi; i++)); do ids+=("$i"); done
done
mapfile -t ids < <(printf '%s\n' "${ids[@]}" | sort -n -u)
scenario=default params=() options=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$(value_of $me "$1" "$@")"; shift 2 ;;
    --planner) v="$(value_of $me "$1" "$@")"; params+=(-p "planner:=$v"); shift 2 ;;
    --option) v="$(value_of $me "$1" "$@")"
              case "$v" in ?*=*) ;; *) echo "$me: --option expects KEY=VALUE, got '$v'" >&2; exit 2 ;; esac
              options+=("$v"); shift 2 ;;
    --publish-every) v="$(value_of $me "$1" "$@")"; need_count $me "$1" "$v"
                     params+=(-p "publish_every:=$v"); shift 2 ;;
    --teammates) v="$(value_of $me "$1" "$@")"; need_one_of $me "$1" "$v" naive olfo
                 params+=(-p "teammates:=$v"); shift 2 ;;
    --seed) v="$(value_of $me "$1" "$@")"; need_seed $me "$1" "$v"; params+=(-p "seed:=$v"); shift 2 ;;
    --key-file) v="$(value_of $me "$1" "$@")"; need_key_file $me "$v"; params+=(-p "key_file:=$(absolute "$v")"); shift 2 ;;
    --team) v="$(value_of $me "$1" "$@")"; need_name $me "$1" "$v"
            params+=(-r "__ns:=/$v" -r "/clock:=/$v/clock"); shift 2 ;;  # the team's own clock too
    --sim-time) params+=(-p "use_sim_time:=true"); shift ;;
    --recorded) params+=(-p "recorded:=true"); shift ;;  # wait for the recorder (run_mission.sh --record)
    --) shift; break ;;
    *) echo "$me: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "${UAV_COOP_RUN_CHECKED:-}" ] || "$WS/setup.sh" --quiet  # run_mission.sh set it up already
# shellcheck disable=SC1091
source "$WS/env.sh"
checked="${UAV_COOP_RUN_CHECKED:-}"
n="${checked##*|}"  # run_mission.sh checked this scenario a moment ago: once is enough
if [ -z "$checked" ] || [ "${checked%|*}" != "$scenario" ] \
   || case "$n" in ''|*[!0-9]*) true ;; *) false ;; esac; then
  n="$(uavcoop check "$scenario" --vehicles)" || exit 2  # validates it, too
fi
for id in "${ids[@]}"; do
  if [ "$id" -ge "$n" ]; then
    echo "$me: ID $id is not a UAV of scenario $scenario (it has $n: 0..$((n - 1)))" >&2; exit 2
  fi
done
if [ -e "$scenario" ]; then scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"; fi
if [ ${#options[@]} -gt 0 ]; then
  json="$(python -c 'import json, sys
out = {}
for kv in sys.argv[1:]:
    k, sep, v = kv.partition("=")
    if not sep or not k:
        sys.exit(f"--option expects KEY=VALUE, got {kv!r}")
    try:
        out[k] = json.loads(v)
    except ValueError:
        out[k] = v
print(json.dumps(out))' "${options[@]}")"
  params+=(-p "planner_options:='$json'")  # a YAML string, not a YAML mapping
fi
if [ ${#ids[@]} -eq 1 ]; then
  exec "$WS/install/lib/uav_agent/agent_node" --ros-args -r "__node:=uav${ids[0]}" -p "uav_id:=${ids[0]}" \
    -p "scenario:=$scenario" ${params[@]+"${params[@]}"} "$@"
fi
# Several: one process, one executor, nodes uav<ID> (uav_agent.agent_node.main_many).
exec "$WS/install/lib/uav_agent/agents_node" --uav-ids "$(IFS=,; echo "${ids[*]}")" --ros-args \
  -p "scenario:=$scenario" ${params[@]+"${params[@]}"} "$@"
