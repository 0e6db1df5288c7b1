#!/usr/bin/env bash
# Bootstrap the workspace, idempotently: ros2_ws/.venv with the pinned wheels (ROS 2 Jazzy
# from PyPI included), then a colcon build of src/ into ros2_ws/build and ros2_ws/install.
# Quick (two hash checks) when nothing changed.
#
#   ros2_ws/setup.sh              set up or bring up to date
#   ros2_ws/setup.sh --force      rebuild the venv from scratch
#   ros2_ws/setup.sh --refreeze   reinstall from requirements.txt and rewrite constraints.txt
#
# Environment: UAV_COOP_PYTHON picks the interpreter (default python3.11, else python3;
# it must be CPython 3.11, the version the ROS 2 Jazzy wheels are built for).
set -euo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$WS")"
VENV="$WS/.venv"
STAMP="$VENV/.uav_coop_setup_stamp"
force=0 refreeze=0 quiet=0
for arg in "$@"; do
  case "$arg" in
    --force) force=1 ;;
    --refreeze) refreeze=1 ;;
    --quiet) quiet=1 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (see --help)" >&2; exit 2 ;;
  esac
done
say() { [ "$quiet" = 1 ] || echo "setup.sh: $*"; }

python="${UAV_COOP_PYTHON:-}"
if [ -z "$python" ]; then
  python="$(command -v python3.11 || command -v python3 || true)"
fi
if [ -z "$python" ] || ! "$python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
  echo "setup.sh: need CPython 3.11 (the ROS 2 Jazzy wheels are cp311); set UAV_COOP_PYTHON" >&2
  exit 1
fi

# Everything that decides what the venv holds goes into the stamp.
stamp_inputs=("$WS/setup.sh" "$WS/requirements.txt" "$WS/constraints.txt")
while IFS= read -r f; do stamp_inputs+=("$f"); done < <(
  find "$REPO/src" -maxdepth 2 \( -name setup.py -o -name setup.cfg -o -name package.xml \) | sort)
want="$(cat "${stamp_inputs[@]}" | sha256sum | cut -d' ' -f1)"

if [ "$force" = 0 ] && [ "$refreeze" = 0 ] && [ -x "$VENV/bin/python" ] \
   && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
  venv_ready=1
else
  venv_ready=0
fi

mkdir -p "$WS/log"
if [ "$venv_ready" = 0 ]; then

if [ "$force" = 1 ]; then rm -rf "$VENV"; fi
if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV"
  "$python" -m venv "$VENV"
fi
rm -f "$STAMP"  # an interrupted install must not look complete

pip=("$VENV/bin/python" -m pip install --disable-pip-version-check --quiet)
# Some machines' pip configuration names local wheel folders that do not exist; pip then
# warns once per package. Those lines say nothing about this project: drop them.
filter_pip() { grep -v "^WARNING: Location '.*' is ignored" >&2 || true; }
if [ "$refreeze" = 1 ]; then
  say "installing from requirements.txt and refreezing constraints.txt"
  "${pip[@]}" -r "$WS/requirements.txt" 2> >(filter_pip)
  { echo "# Full pinned dependency tree (pip freeze of a fresh ros2_ws/.venv). Regenerate with"
    echo "# ros2_ws/setup.sh --refreeze after changing requirements.txt."
    "$VENV/bin/python" -m pip freeze --exclude-editable | grep -v '^uav.coop'; } > "$WS/constraints.txt.new"
  mv "$WS/constraints.txt.new" "$WS/constraints.txt"
else
  say "installing pinned wheels"
  "${pip[@]}" -c "$WS/constraints.txt" -r "$WS/requirements.txt" 2> >(filter_pip)
fi

# The ROS-free core, editable so that a source change needs no reinstall.
say "installing src/uav_coop"
"${pip[@]}" --no-deps --no-build-isolation -e "$REPO/src/uav_coop" 2> >(filter_pip)

# The ROS wheels' CMake exports name the include paths of the machine they were built on.
"$VENV/bin/python" "$WS/tools/fix_cmake_paths.py" >/dev/null

# Recompute: --refreeze may have rewritten constraints.txt.
cat "${stamp_inputs[@]}" | sha256sum | cut -d' ' -f1 > "$STAMP"
say "venv ready ($VENV)"
fi

# --- colcon build of src/ -------------------------------------------------------------------
# --symlink-install: Python sources are linked, so editing them needs no rebuild; only what
# changes a build (manifests, CMake, interfaces, entry points) goes into the stamp.
BUILD_STAMP="$WS/install/.uav_coop_build_stamp"
build_inputs=("$STAMP")
while IFS= read -r f; do build_inputs+=("$f"); done < <(
  find "$REPO/src" -maxdepth 3 \( -name package.xml -o -name CMakeLists.txt -o -name setup.py \
    -o -name setup.cfg -o -name '*.msg' -o -name '*.srv' \) -not -path '*/bench/*' | sort)
want_build="$( { printf '%s\n' "${build_inputs[@]}"; cat "${build_inputs[@]}"; } | sha256sum | cut -d' ' -f1)"
if [ "$force" = 0 ] && [ -f "$BUILD_STAMP" ] && [ "$(cat "$BUILD_STAMP")" = "$want_build" ]; then
  say "up to date ($WS/install)"
  exit 0
fi
say "colcon build of src/ (log: $WS/log)"
rm -f "$BUILD_STAMP"
if ! ( cd "$WS" && PATH="$VENV/bin:$PATH" VIRTUAL_ENV="$VENV" AMENT_PREFIX_PATH="$VENV" \
       CMAKE_PREFIX_PATH="$VENV" "$VENV/bin/colcon" --log-base "$WS/log" build \
       --base-paths "$REPO/src" --build-base "$WS/build" --install-base "$WS/install" \
       --merge-install --symlink-install --event-handlers console_cohesion+ console_start_end- \
       > "$WS/log/setup_colcon.txt" 2>&1 ); then
  tail -40 "$WS/log/setup_colcon.txt" >&2
  echo "setup.sh: colcon build failed; the full output is in $WS/log/setup_colcon.txt" >&2
  exit 1
fi
# numba compiles the search's kernels once per machine and caches them beside their source:
# now, rather than in the first mission's first step (or in every test worker at once).
say "compiling the search's numba kernels"
if ! PYTHONPATH="$REPO/src/uav_coop" "$VENV/bin/python" -c \
    "from uav_coop.search import compiled; compiled.warm_up(); compiled.warm_up_horizon(); compiled.use_for_small_grids()" \
    > "$WS/log/setup_numba.txt" 2>&1; then
  echo "setup.sh: compiling the numba kernels failed (they will compile on first use); see $WS/log/setup_numba.txt" >&2
fi
echo "$want_build" > "$BUILD_STAMP"
say "done ($WS/install)"
