#!/usr/bin/env bash
# The `uavcoop` command, bootstrapping the workspace first if needed.
#   ros2_ws/uavcoop.sh run default --out out/default
#   ros2_ws/uavcoop.sh montecarlo --out out/mc
#   ros2_ws/uavcoop.sh --help
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$WS/setup.sh" --quiet
# The message definitions a recording carries (uavcoop run --record) are read from the
# interface packages: the workspace's and the venv's.
export AMENT_PREFIX_PATH="$WS/install:$WS/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# setup.cfg installs console scripts where ROS looks (lib/uav_coop), so call the module.
exec "$WS/.venv/bin/python" -m uav_coop.cli "$@"
