#!/usr/bin/env bash
# The main job: one mission as a distributed ROS 2 system. Bootstraps the workspace if
# needed, picks a free ROS domain (loopback only), starts the world, one process per UAV and
# the ground station if the scenario has one, waits for the mission to end, stops every
# child on exit or Ctrl-C, prints a summary and leaves results.json, trajectories.png (and
# transit.png for an ingress) and the nodes' logs in DIR.
#
#   ros2_ws/run_mission.sh [--scenario FILE|NAME] [--out DIR] [--seed N] [--planner NAME]
#                          [--teammates naive|olfo] [--deadline SECONDS] [--timeout SECONDS]
#                          [--pace SECONDS] [--domain N] [--team NAME] [--sim-time]
#                          [--record BAG] [--record-dry-run] [--foxglove PORT]
#                          [--uavs-per-process K|auto] [--startup-timeout S]
#                          [--chaos MS] [--chaos-seed N]
#
# Defaults: --scenario ingress (ingress then search: transit along the ground station's
# Pareto paths past a pop-up threat, then MPPP search), --out out/mission, the scenario's
# seed, planner and teammate policy,
# --deadline 2 (per step phase), --timeout 600 (whole mission, wall seconds); --pace S
# makes each step last at least S wall seconds, to watch the mission with ros2.sh.
# --domain N: use ROS domain N instead of claiming a free one (e.g. to share it with another
# team); --team NAME: run every node in namespace /NAME (two teams can share a domain);
# --sim-time: every node runs with use_sim_time:=true on the world's /clock.
# --record BAG: a recorder node writes every topic of the mission into the rosbag2 folder
# BAG (MCAP; it must not exist), the mission waiting for it so the bag misses nothing;
# with --record-dry-run it takes every message but writes none (what taking them costs).
# --foxglove PORT: serve the mission live over the Foxglove WebSocket protocol on
# ws://localhost:PORT (with --pace to watch it; docs/ros.md, Record and watch).
# --uavs-per-process K: the UAV nodes K to a process, on one executor (start_uavs.sh); the
# mission and its results.json are the same in every layout. Default auto: the layout measured
# fastest here (the UAVs over as many processes as cores); 1: a process per UAV.
# --startup-timeout S: how long the world waits for every UAV to connect before it starts
# without the missing ones (default: 60 s, or 4 s per process started if that is longer).
# --chaos MS: every node delays each message's callback by a seeded random 0..MS ms (a test
# of the protocol under odd timings: the mission and its results.json must not change);
# --chaos-seed N seeds those delays (default 0).
set -euo pipefail
# The whole script is one function, called on the last line: bash parses all of it before it
# runs any, so a signal's trap can never run while the parser is mid-file (a SIGINT once
# ended in a parse error in the interrupt trap).
main() {
# From the first line on, an interrupt ends the script with 130 and says so (the clean-up,
# once there is something to clean, runs on the exit); a second one while stopping is moot.
on_signal() {
  trap '' INT TERM
  echo "run_mission.sh: interrupted" >&2
  exit 130
}
trap on_signal INT TERM
argv=("$@")
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=tools/args.sh
source "$WS/tools/args.sh"
me=run_mission.sh
scenario=ingress out=out/mission seed="" planner="" teammates="" deadline=2 timeout=600 pace=0 domain="" team="" sim_time=no
record="" foxglove="" record_dry=no per_process=auto startup_timeout="" chaos=0 chaos_seed=0
usage() { sed -n '2,35p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$(value_of $me "$1" "$@")"; shift 2 ;;
    --out) out="$(value_of $me "$1" "$@")"; shift 2 ;;
    --seed) seed="$(value_of $me "$1" "$@")"; need_seed $me "$1" "$seed"; shift 2 ;;
    --planner) planner="$(value_of $me "$1" "$@")"; shift 2 ;;
    --teammates) teammates="$(value_of $me "$1" "$@")"; need_one_of $me "$1" "$teammates" naive olfo; shift 2 ;;
    --deadline) deadline="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$deadline" 0.001; shift 2 ;;
    --timeout) timeout="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$timeout" 0.001; shift 2 ;;
    --domain) domain="$(value_of $me "$1" "$@")"; need_domain $me "$1" "$domain"; shift 2 ;;
    --team) team="$(value_of $me "$1" "$@")"; need_name $me "$1" "$team"; shift 2 ;;
    --sim-time) sim_time=yes; shift ;;
    --record) record="$(value_of $me "$1" "$@")"; shift 2 ;;
    --record-dry-run) record_dry=yes; shift ;;
    --foxglove) foxglove="$(value_of $me "$1" "$@")"; need_port $me "$1" "$foxglove"; shift 2 ;;
    --pace) pace="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$pace" 0; shift 2 ;;
    --uavs-per-process) per_process="$(value_of $me "$1" "$@")"
                        if [ "$per_process" != auto ] && ! [[ "$per_process" =~ ^0*[1-9][0-9]{0,5}$ ]]; then
                          echo "$me: $1 must be auto or a number of UAVs (at least 1), got '$per_process'" >&2; exit 2
                        fi
                        [ "$per_process" = auto ] || per_process=$((10#$per_process)); shift 2 ;;
    --chaos) chaos="$(value_of $me "$1" "$@")"
             if ! [[ "$chaos" =~ ^[0-9]+([.][0-9]*)?$ ]] || ! awk -v v="$chaos" 'BEGIN { exit !(v <= 10000) }'; then
               echo "$me: $1 must be a number of milliseconds from 0 to 10000, got '$chaos'" >&2; exit 2
             fi; shift 2 ;;
    --chaos-seed) chaos_seed="$(value_of $me "$1" "$@")"; need_seed $me "$1" "$chaos_seed"; shift 2 ;;
    --startup-timeout) startup_timeout="$(value_of $me "$1" "$@")"; need_seconds $me "$1" "$startup_timeout" 0.1; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run_mission.sh: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done

[ -n "${UAV_COOP_DOMAIN_FD:-}" ] || "$WS/setup.sh" --quiet  # once, before the claim's re-run
# shellcheck disable=SC1091
source "$WS/env.sh"

# A free domain, claimed as ROS 2's own tests claim one (domain_coordinator's port, on
# loopback: uav_coop_ros/domains.py). The script runs again in a process that holds the
# claiming socket, and every node it starts inherits it: the domain stays claimed while any
# process of the mission runs (this script killed with -9, its nodes still flying), and is
# free once the last one ends. --domain N skips the claim.
if [ -z "$domain" ] && [ -z "${UAV_COOP_DOMAIN_FD:-}" ]; then
  exec python -m uav_coop_ros.domains --exec bash "${BASH_SOURCE[0]}" ${argv[@]+"${argv[@]}"}
fi
if [ -n "${UAV_COOP_DOMAIN_FD:-}" ]; then
  [ -n "$domain" ] || domain="$UAV_COOP_DOMAIN"
  unset UAV_COOP_DOMAIN UAV_COOP_DOMAIN_FD  # a mission a child would start claims its own
fi

# Validate before any node starts: a bad scenario or planner exits 2 with the problem named.
# One call answers every question the script has of the scenario (each costs an interpreter).
facts="$(uavcoop check "$scenario" --vehicles --ground-node ${planner:+--planner "$planner"})" || exit 2
{ read -r n; read -r ground; } <<< "$facts"  # the UAVs; a station, or a transit's reference paths
if [ "$record_dry" = yes ] && [ -z "$record" ]; then
  echo "run_mission.sh: --record-dry-run needs --record BAG" >&2; exit 2
fi
if [ -n "$record" ]; then
  uavcoop bag check-target "$record" || exit 2
  record="$(absolute "$record")"
fi
if [ "$per_process" = auto ]; then
  per_process="$(auto_uavs_per_process "$n")"
fi

export ROS_DOMAIN_ID="$domain"
# The start scripts skip what this script did (set-up, the scenario's check): "SCENARIO|UAVs".
export UAV_COOP_RUN_CHECKED="$scenario|$n"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

# One mission per output folder: a second one into the same --out would mix their files.
if [ -e "$out" ] && [ ! -d "$out" ]; then
  echo "run_mission.sh: --out $out: is a file, not a folder" >&2; exit 2
fi
mkdir -p "$out" 2>/dev/null || { echo "run_mission.sh: --out $out: cannot make that folder" >&2; exit 2; }
# The lock is on the folder itself (as uavcoop run's): no lock file, so no planted link to follow.
exec {outfd}<"$out"
if ! flock -n "$outfd"; then
  echo "run_mission.sh: another mission is writing into $out; give this one another --out" >&2
  exit 2
fi
# The mission runs in a fresh folder and its files replace the previous results only once it
# has succeeded: a failed or interrupted rerun never destroys what was there.
run_dir="$(mktemp -d "$out/.run.XXXXXX")"
mkdir -p "$run_dir/logs"
# The mission's secret: every control message carries a tag under a key derived from it
# (docs/ros.md, Authentication); nodes of other missions on the domain cannot forge one.
# Made in a private folder and removed from it at once: the nodes read it through a
# descriptor they inherit (/dev/fd/N), so no copy of it outlives the mission, however it ends.
keydir="$(mktemp -d)"
chmod 700 "$keydir"
python -m uav_coop_ros.keyfile "$keydir/mission.key"
exec {keyfd}<"$keydir/mission.key"
rm -rf "$keydir"
key_file="/dev/fd/$keyfd"
pids=()
cleanup() {
  trap - EXIT
  trap '' INT TERM  # the clean-up runs whole: another Ctrl-C cannot cut it short (it is bounded)
  for pid in ${pids[@]+"${pids[@]}"}; do kill -TERM -- "-$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    alive=0
    for pid in ${pids[@]+"${pids[@]}"}; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for pid in ${pids[@]+"${pids[@]}"}; do kill -KILL -- "-$pid" 2>/dev/null || true; done
  # Fast DDS's shared-memory segments outlive a killed process; the tool removes those whose
  # owner is gone (never a live process's).
  fastdds shm clean >/dev/null 2>&1 || true
  # ...but not a port whose owner left cleanly while a peer of it was killed (uav_coop_ros/shm.py).
  python -m uav_coop_ros.shm --quiet 2>/dev/null || true
  # A mission stopped before its end (Ctrl-C, SIGTERM, --timeout): the world left what it had,
  # flagged partial. It goes to DIR/partial, never over a complete DIR/results.json.
  if [ -f "$run_dir/results.json" ] && grep -q '"partial"' "$run_dir/results.json"; then
    rm -rf "$out/partial"
    mv "$run_dir" "$out/partial"
    echo "run_mission.sh: the mission was stopped; what it had is in $out/partial (results.json flagged" \
      "partial, and the logs); the previous results in $out, if any, are untouched" >&2
  fi
}
trap cleanup EXIT

# What every node gets: its team's namespace, and sim time if asked.
every=()
[ -n "$team" ] && every+=(--team "$team")
[ "$sim_time" = yes ] && every+=(--sim-time)
[ -n "$record" ] && every+=(--recorded)  # every node waits until the recorder hears it
if [ -z "$startup_timeout" ]; then  # every process imports rclpy and joins discovery: on few cores, slowly
  uav_processes=$(( (n + per_process - 1) / per_process ))
  startup_timeout=$(( 4 * (uav_processes + 2) > 60 ? 4 * (uav_processes + 2) : 60 ))
fi
world_args=(--scenario "$scenario" --out "$run_dir" --deadline "$deadline" --pace "$pace" --key-file "$key_file")
world_args+=(--startup-timeout "$startup_timeout")
world_args+=(${every[@]+"${every[@]}"})
[ -n "$seed" ] && world_args+=(--seed "$seed")
# Chaos (--chaos): ROS parameters every node takes after its script's own options.
chaos_ros=()
[ "$chaos" != 0 ] && chaos_ros+=(-p "chaos_ms:=$(as_double "$chaos")" -p "chaos_seed:=$chaos_seed")
world_ros=(${chaos_ros[@]+"${chaos_ros[@]}"})
[ -n "$planner" ] && world_ros+=(-p "planner:=$planner")  # recorded in results.json
[ -n "$teammates" ] && world_ros+=(-p "teammates:=$teammates")
[ ${#world_ros[@]} -gt 0 ] && world_args+=(-- "${world_ros[@]}")
uav_args=(--scenario "$scenario" --key-file "$key_file" ${every[@]+"${every[@]}"})
[ -n "$planner" ] && uav_args+=(--planner "$planner")
[ -n "$teammates" ] && uav_args+=(--teammates "$teammates")
[ -n "$seed" ] && uav_args+=(--seed "$seed")  # their own draws (sensing errors) follow it too
[ ${#chaos_ros[@]} -gt 0 ] && uav_args+=(-- "${chaos_ros[@]}")

started_us=${EPOCHREALTIME//[.,]/}  # µs (the decimal point is the locale's)
recorder_pid=""
if [ -n "$record" ]; then
  rec_args=(--bag "$record" --key-file "$key_file" --scenario "$scenario")
  [ -n "$team" ] && rec_args+=(--team "$team")
  [ -n "$seed" ] && rec_args+=(--seed "$seed")
  [ -n "$planner" ] && rec_args+=(--planner "$planner")
  [ "$record_dry" = yes ] && rec_args+=(--dry-run)
  setsid "$WS/start_recorder.sh" "${rec_args[@]}" > "$run_dir/logs/recorder.log" 2>&1 &
  recorder_pid=$!
  pids+=("$recorder_pid")
fi
if [ -n "$foxglove" ]; then
  fox_args=(--port "$foxglove")
  [ -n "$team" ] && fox_args+=(--team "$team")
  setsid "$WS/start_foxglove.sh" "${fox_args[@]}" > "$run_dir/logs/foxglove.log" 2>&1 &
  pids+=("$!")
  echo "  live view: ws://localhost:$foxglove in Foxglove (layout docs/viewers/uav_coop.foxglove.json)" >&2
fi
setsid "$WS/start_world.sh" "${world_args[@]}" > "$run_dir/logs/world.log" 2>&1 &
world_pid=$!
pids+=("$world_pid")
processes=0
for ((i = 0; i < n; i += per_process)); do
  last=$(( i + per_process - 1 < n - 1 ? i + per_process - 1 : n - 1 ))
  if [ "$last" -eq "$i" ]; then
    setsid "$WS/start_uav.sh" "$i" "${uav_args[@]}" > "$run_dir/logs/uav$i.log" 2>&1 &
  else  # UAVs i..last in one process, one executor
    setsid "$WS/start_uavs.sh" "$i-$last" "${uav_args[@]}" > "$run_dir/logs/uav$i-$last.log" 2>&1 &
  fi
  pids+=("$!")
  processes=$((processes + 1))
done
station=""
if [ "$ground" = yes ]; then
  ground_args=(--scenario "$scenario" --key-file "$key_file" ${every[@]+"${every[@]}"})
  [ ${#chaos_ros[@]} -gt 0 ] && ground_args+=(-- "${chaos_ros[@]}")
  setsid "$WS/start_ground.sh" "${ground_args[@]}" > "$run_dir/logs/ground.log" 2>&1 &
  pids+=("$!")
  station=" + ground node"
fi
plural=processes; [ "$processes" -eq 1 ] && plural=process
echo "run_mission.sh: domain $ROS_DOMAIN_ID, team /$team, world + $n UAVs in $processes $plural$station; logs in $out/logs" \
  "(in $run_dir/logs while it runs)" >&2
echo "  inspect: ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE ros2_ws/ros2.sh topic list" >&2

rc=0
if command -v timeout >/dev/null; then
  # Poll the world; a mission that outlives --timeout is stopped. A world that has written
  # results.json (atomically, at the very end) but has not exited 10 s later is stuck in
  # DDS shutdown: Fast DDS 2.14 can deadlock destroying a writer while its peers leave
  # (eProsima/Fast-DDS#6502, seen once in 16-UAV runs). The results are complete; stop it.
  # Bash builtins only (EPOCHSECONDS, arithmetic), no command substitution: bash 5.2 runs a
  # SIGINT's trap in a broken parser state ("interrupt trap: unexpected EOF while looking for
  # matching \`)'", exit 2) when it comes during a $(...) inside $((...)), as it did here.
  whole=${timeout%%.*}
  whole=$((10#${whole:-0}))
  [[ "$timeout" == *.*[1-9]* ]] && whole=$((whole + 1))  # --timeout 1.5: up to 2 s
  deadline_at=$((EPOCHSECONDS + whole))
  written_at=""
  while kill -0 "$world_pid" 2>/dev/null; do
    if [ "$EPOCHSECONDS" -ge "$deadline_at" ]; then
      echo "run_mission.sh: the mission did not end within $timeout s; stopping it" >&2
      rc=1; break
    fi
    if [ -f "$run_dir/results.json" ]; then
      [ -n "$written_at" ] || written_at=$EPOCHSECONDS
      if [ $((EPOCHSECONDS - written_at)) -ge 10 ]; then
        echo "run_mission.sh: the world wrote results.json but did not exit within 10 s (a Fast DDS shutdown" \
          "deadlock, eProsima/Fast-DDS#6502); stopping it" >&2
        stuck=1; break
      fi
    fi
    sleep 0.2 & wait $! || true  # a signal runs its trap at once, not after the sleep
  done
fi
if [ "$rc" = 0 ] && [ -z "${stuck:-}" ]; then wait "$world_pid" || rc=$?; fi
record_failed=""
if [ -n "$recorder_pid" ]; then
  # The recorder closes its bag shortly after the final status; give it that time.
  for _ in $(seq 150); do kill -0 "$recorder_pid" 2>/dev/null || break; sleep 0.1; done
  rec_rc=0
  kill -0 "$recorder_pid" 2>/dev/null || { wait "$recorder_pid" || rec_rc=$?; }
  if [ "$rec_rc" = 0 ] && [ -f "$record/metadata.yaml" ]; then echo "  bag: $record" >&2
  else
    # A bag that is not whole (a full disk, a recorder that failed or never closed) is no
    # success, whatever the mission did: say so, keep what the mission wrote, exit 1.
    why=$(grep -m1 -o 'recording failed: .*' "$run_dir/logs/recorder.log" 2>/dev/null || true)
    record_failed="run_mission.sh: the recording failed, $record is not a whole bag (recorder exit $rec_rc${why:+; $why}); see $out/logs/recorder.log"
    echo "$record_failed" >&2
  fi
fi
wall_us=$((${EPOCHREALTIME//[.,]/} - started_us))
printf -v wall '%d.%02d' $((wall_us / 1000000)) $((wall_us % 1000000 / 10000))
if [ "$rc" != 0 ] || [ ! -f "$run_dir/results.json" ]; then
  if ! kill -0 "$world_pid" 2>/dev/null; then
    echo "run_mission.sh: the world exited with status $rc; its log (all logs in $run_dir/logs):" >&2
    tail -20 "$run_dir/logs/world.log" >&2
  fi  # else --timeout: cleanup stops the world, which leaves what it had (DIR/partial)
  echo "run_mission.sh: the previous results in $out, if any, are untouched" >&2
  exit "$(( rc == 0 ? 1 : rc ))"
fi
uavcoop report "$run_dir/results.json" --scenario "$scenario" --out "$run_dir" | sed "s#$run_dir#$out#g"
# Only now do the new files replace the old: logs first, results.json last (each a rename).
rm -rf "$out/logs.old"
[ -d "$out/logs" ] && mv "$out/logs" "$out/logs.old"
mv "$run_dir/logs" "$out/logs"
rm -rf "$out/logs.old"
for f in transit.png trajectories.png; do
  if [ -f "$run_dir/$f" ]; then mv -f "$run_dir/$f" "$out/$f"; else rm -f "$out/$f"; fi  # no stale plot of another scenario
done
mv -f "$run_dir/results.json" "$out/results.json"
rmdir "$run_dir" 2>/dev/null || true
echo "  results: $out/results.json (process wall time $wall s)"
if [ -n "$record_failed" ]; then echo "$record_failed" >&2; exit 1; fi
}

main "$@"
