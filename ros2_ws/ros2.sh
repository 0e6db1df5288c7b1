#!/usr/bin/env bash
# Inspect a running mission like `ros2 ...` (the ros2 CLI has no wheel; on a full ROS 2
# Jazzy install `ros2 ...` answers the same):
#   ros2_ws/ros2.sh node list | node info NODE
#   ros2_ws/ros2.sh topic list [-t] | info TOPIC [-v] | echo TOPIC [--once] [--field F] [--no-arr]
#                   | hz TOPIC | bw TOPIC | pub TOPIC TYPE [VALUES] [--once | -t N] [-r HZ]
#   ros2_ws/ros2.sh param list NODE | param get NODE NAME | param describe NODE NAME
#   ros2_ws/ros2.sh interface show TYPE
# Use the mission's domain: ROS_DOMAIN_ID=N (run_mission.sh prints it). `--help` after any
# verb says more.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$WS/setup.sh" --quiet
# shellcheck disable=SC1091
source "$WS/env.sh"
exec python "$WS/tools/ros2tool.py" "$@"
