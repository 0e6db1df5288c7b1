#!/usr/bin/env bash
# Run the whole test suite (the README's test command; .ci/run calls it). Bootstraps the
# workspace first if needed. Extra arguments go to pytest, e.g. `ros2_ws/test.sh -k bounds`.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$WS")"
"$WS/setup.sh" --quiet
# shellcheck disable=SC1091
source "$WS/env.sh"
# Tests talk over loopback only; tests/conftest.py gives this run its own ROS domain.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$REPO"
exec python -m pytest "$@"
