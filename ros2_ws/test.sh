#!/usr/bin/env bash
# Run the test suite (the README's test command; .ci/run calls it). Bootstraps the workspace
# first if needed.
#
#   ros2_ws/test.sh               all of it: the core, conversions, in-process and multi-process
#                                 ROS tests (CI runs this)
#   ros2_ws/test.sh --quick       the edit loop: every test that starts no second process
#   ros2_ws/test.sh --workers N   N pytest workers side by side (default: twice the cores for
#                                 the whole suite, whose tests mostly wait; the cores for
#                                 --quick); 0 runs in this one process
#   ros2_ws/test.sh -- ARGS       ARGS go to pytest as they are, e.g. -- -k bounds -x
#
# Other arguments go to pytest too (`ros2_ws/test.sh tests/core -k bounds`). Each worker
# claims its own ROS domains and temporary folders (tests/ros/conftest.py, pytest's tmp_path).
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$WS")"
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }  # the header above
quick=0 workers="" args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1; shift ;;
    --workers)
      [ $# -ge 2 ] || { echo "test.sh: --workers needs a number (0: no workers)" >&2; exit 2; }
      [[ "$2" =~ ^[0-9]{1,3}$ ]] || { echo "test.sh: --workers must be a number from 0 to 999, got '$2'" >&2; exit 2; }
      workers=$((10#$2)); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; args+=("$@"); break ;;
    *) args+=("$1"); shift ;;
  esac
done
"$WS/setup.sh" --quiet
# shellcheck disable=SC1091
source "$WS/env.sh"
# Tests talk over loopback only; tests/ros/conftest.py gives each worker its own ROS domain.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# The machine's cores (nproc also reads OMP_NUM_THREADS, which says nothing of them).
cores="$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc 2>/dev/null || echo 2)"
if [ -z "$workers" ]; then
  if [ "$quick" = 1 ]; then workers="$cores"; else workers=$((2 * cores)); fi
fi
pytest_args=()
if [ "$quick" = 1 ]; then
  pytest_args+=(-m "not processes")
  # The schedules each deterministic-simulation family tries (tests/core/test_schedules.py):
  # a tenth of the whole suite's 500 in the edit loop, unless set.
  export UAV_COOP_DST_EXAMPLES="${UAV_COOP_DST_EXAMPLES:-50}"
fi
# Tests go to workers in the order tests/conftest.py sets (the long multi-process ones first:
# --no-loadscope-reorder); the tests of one shared run (tests/shared_runs.py: a parity case, a
# recording) go to one worker together, which flies the run once while the others go on with
# their own (--dist loadgroup, grouped by tests/conftest.py's scheduler): a worker that asked
# for a run another one was flying had sat waiting for it, 75 to 100 s each in CI.
[ "$workers" -gt 0 ] && pytest_args+=(-n "$workers" --dist loadgroup --no-loadscope-reorder)
cd "$REPO"
exec python -m pytest ${pytest_args[@]+"${pytest_args[@]}"} ${args[@]+"${args[@]}"}
