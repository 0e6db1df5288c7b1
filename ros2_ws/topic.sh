#!/usr/bin/env bash
# `ros2_ws/topic.sh ARGS` is `ros2_ws/ros2.sh topic ARGS` (kept for its users).
exec "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/ros2.sh" topic "$@"
