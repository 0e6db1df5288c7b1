#!/usr/bin/env bash
# Run the whole test suite (the README's test command; .ci/run calls it). Bootstraps the
# workspace first if needed. Extra arguments go to pytest, e.g. `ros2_ws/test.sh -k bounds`.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$WS")"
"$WS/setup.sh" --quiet
cd "$REPO"
exec "$WS/.venv/bin/python" -m pytest "$@"
