#!/usr/bin/env bash
# Inspect topics like `ros2 topic` (the ros2 CLI has no wheel; on a full ROS 2 Jazzy install
# `ros2 topic ...` works the same):
#   ros2_ws/topic.sh list [-t] | info TOPIC [-v] | echo TOPIC [--once] | hz TOPIC
# Use the mission's domain: ROS_DOMAIN_ID=N (run_mission.sh prints it).
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$WS/setup.sh" --quiet
# shellcheck disable=SC1091
source "$WS/env.sh"
exec python "$WS/tools/topic.py" "$@"
