#!/usr/bin/env bash
# The `uavcoop` command, bootstrapping the workspace first if needed.
#   ros2_ws/uavcoop.sh run default --out out/default
#   ros2_ws/uavcoop.sh montecarlo --out out/mc
#   ros2_ws/uavcoop.sh --help
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$WS/setup.sh" --quiet
# The workspace's environment: the message definitions a recording carries (uavcoop run
# --record) come from its interface packages, and uavcoop bag replay starts a ROS node.
# shellcheck disable=SC1091
source "$WS/env.sh"
# setup.cfg installs console scripts where ROS looks (lib/uav_coop), so call the module.
exec "$WS/.venv/bin/python" -m uav_coop.cli "$@"
