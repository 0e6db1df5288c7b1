"""Benchmark of process layouts (issue: scale, items 1 and 7): UAV nodes per process.

For each team size (default 4, 8, 16, 32, 64 UAVs on the default 50 x 50 scenario, border
starts) and each layout (a process per UAV; the UAVs split over as many processes as the
machine has cores; all in one process), the same mission runs through
``ros2_ws/run_mission.sh --uavs-per-process K`` exactly as a user would start it. Rounds are
interleaved (every layout once per round, then the next round), so drift hits all alike; the
table shows the median over rounds, every round's rate, and the rate over the one process
per UAV's, measured side by side. Beside them: the rclpy loopback round trip (RTT) and the
protocol floor, the lock-step exchange against null UAVs (one process each) that plan
nothing: bench_lockstep.py's, run here in the same session.

Targets (issue 17, 2 cores): >= 300 steps/s with 4 UAVs, >= 50 with 16, 64 runs to
completion. The fastest layout per team size is what ``run_mission.sh``'s default
(``--uavs-per-process auto``: the UAVs over as many processes as cores) should pick; the
table says whether it does.

With --out DIR writes DIR/layouts.json and DIR/layouts.md; committed: tests/bench/results.
Run: source ros2_ws/env.sh && python tests/bench/ros/bench_layouts.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from uav_coop.scenario import scenario_to_dict
from uav_coop_ros.domains import claim_domain

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_lockstep import protocol_floor, rtt_floor, team_scenario
from benchlib import WS, add_out_argument, int_list, machine, positive, publish, run_mission_sh

TARGETS = {4: 300.0, 16: 50.0}
AGENT_CPU = re.compile(r"this UAV used ([0-9.]+) ms CPU per step")


def auto_per_process(m: int) -> int:
    """What ``run_mission.sh --uavs-per-process auto`` picks for ``m`` UAVs (its own rule)."""
    script = f'source "{WS}/tools/args.sh"; auto_uavs_per_process {m}'
    return int(subprocess.run(["bash", "-c", script], capture_output=True, text=True, check=True).stdout)


def layouts(m: int, cores: int) -> dict[str, int]:
    """Layout name -> UAVs per process, for ``m`` UAVs (duplicates dropped)."""
    wanted = {"process per UAV": 1, f"{min(cores, m)} processes": math.ceil(m / min(cores, m)), "one process": m}
    out: dict[str, int] = {}
    for name, k in wanted.items():
        if k not in out.values():
            out[name] = k
    return out


def one_run(path: Path, out: Path, per_process: int, timeout: float) -> dict:
    run_mission_sh(["--scenario", str(path), "--out", str(out), "--uavs-per-process", str(per_process)], timeout)
    doc = json.loads((out / "results.json").read_text())
    timing = doc["timing"]
    # Each node reports its process's CPU (time.process_time): a packed process's nodes report
    # the same process, so each log (one process) counts once, by its last, largest report.
    agent_cpu = [
        max(float(v) for v in found)
        for log in (out / "logs").glob("uav*.log")
        if (found := AGENT_CPU.findall(log.read_text()))
    ]
    world_cpu = timing.get("cpu_ms_per_step", 0.0)
    return {
        "steps": timing["steps"],
        "steps_per_s": timing["steps_per_s"],
        "cpu_ms_per_step_total": round(world_cpu + sum(agent_cpu), 2),
        "outcome": {k: doc[k] for k in ("steps", "all_found", "credits")},
        # A UAV that did not connect in time, or missed its deadlines, flew no part of it.
        "all_uavs_flew": "lost UAVs none" in (out / "logs" / "world.log").read_text(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--uavs", type=int_list, default=[4, 8, 16, 32, 64], help="team sizes (default 4,8,16,32,64)")
    parser.add_argument("--rounds", type=positive, default=5, help="interleaved rounds (default 5)")
    parser.add_argument(
        "--large-rounds",
        type=positive,
        default=1,
        help="rounds for teams of more than 16 UAVs, whose missions take minutes (default 1)",
    )
    parser.add_argument("--k-max", type=positive, default=120, help="mission length limit in steps (default 120)")
    parser.add_argument("--floor-steps", type=positive, default=200, help="steps of the protocol floor (default 200)")
    parser.add_argument(
        "--floor-up-to",
        type=positive,
        default=32,
        help="measure the protocol floor up to this team size (default 32: 64 null-UAV processes did not all "
        "connect within 320 s on 2 cores)",
    )
    parser.add_argument("--pings", type=positive, default=300, help="round trips timed for the RTT (default 300)")
    parser.add_argument("--timeout", type=positive, default=900, help="wall seconds per mission (default 900)")
    add_out_argument(parser, "layouts.json and layouts.md")
    args = parser.parse_args(argv)
    cores = os.cpu_count() or 1
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain, _lock = claim_domain()  # held until this process ends; run_mission.sh claims its own
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    print(f"the loopback round trip, {args.pings} pings", file=sys.stderr, flush=True)
    rtt = rtt_floor(args.pings)
    print(json.dumps({"rtt": rtt}), flush=True)
    # Fast DDS's shared-memory files of an earlier, killed run would make its ports fail.
    subprocess.run(["fastdds", "shm", "clean"], capture_output=True, check=False)
    floors: dict[int, dict | None] = {}
    for m in args.uavs:
        if m > args.floor_up_to:
            floors[m] = None
            continue
        print(f"the protocol floor with {m} null UAVs, {args.floor_steps} steps", file=sys.stderr, flush=True)
        try:
            floors[m] = protocol_floor(m, args.floor_steps)
        except RuntimeError as exc:  # e.g. 64 null UAV processes that did not all connect in time
            print(f"protocol floor with {m} UAVs: {exc}; reported as not measured", file=sys.stderr)
            floors[m] = None
    print(json.dumps({"floors": floors}), flush=True)
    runs: dict[tuple[int, str], list[dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        paths = {}
        for m in args.uavs:
            paths[m] = Path(tmp) / f"team{m}.yaml"
            paths[m].write_text(yaml.safe_dump(scenario_to_dict(team_scenario(m, args.k_max))))
        for r in range(args.rounds):
            for m in args.uavs:
                if m > 16 and r >= args.large_rounds:
                    continue
                for name, k in layouts(m, cores).items():
                    t0 = time.perf_counter()
                    got = one_run(paths[m], Path(tmp) / f"out-{m}-{k}-{r}", k, args.timeout)
                    runs.setdefault((m, name), []).append(got)
                    print(
                        f"round {r + 1}/{args.rounds}: {m} UAVs, {name}: {got['steps_per_s']} steps/s "
                        f"({time.perf_counter() - t0:.0f} s)",
                        file=sys.stderr,
                        flush=True,
                    )
    rows = []
    auto = {m: auto_per_process(m) for m in args.uavs}
    for m in args.uavs:
        per_uav = statistics.median(r["steps_per_s"] for r in runs[(m, "process per UAV")])
        medians = {name: statistics.median(x["steps_per_s"] for x in runs[(m, name)]) for name in layouts(m, cores)}
        # A layout whose UAVs did not all connect flew a smaller team: it is not a candidate.
        complete = [n for n in medians if all(x["all_uavs_flew"] for x in runs[(m, n)])] or list(medians)
        fastest = max(complete, key=lambda n: medians[n])
        for name, k in layouts(m, cores).items():
            got = runs[(m, name)]
            outcomes = {json.dumps(x["outcome"], sort_keys=True) for x in got}
            target = TARGETS.get(m)
            rows.append(
                {
                    "uavs": m,
                    "layout": name,
                    "uavs_per_process": k,
                    "processes": math.ceil(m / k),
                    "steps": got[0]["steps"],
                    "same_outcome_every_round": len(outcomes) == 1,
                    "all_uavs_flew_every_round": all(x["all_uavs_flew"] for x in got),
                    "steps_per_s_median": medians[name],
                    "steps_per_s_rounds": [x["steps_per_s"] for x in got],
                    "over_process_per_uav": round(medians[name] / per_uav, 2),
                    "cpu_ms_per_step_median": statistics.median(x["cpu_ms_per_step_total"] for x in got),
                    "fastest": name == fastest,
                    "auto": k == auto[m],
                    "protocol_floor_steps_per_s": None if floors[m] is None else floors[m]["steps_per_s"],
                    "target_steps_per_s": target,
                    "meets_target": None if target is None else medians[fastest] >= target and name == fastest,
                }
            )
    outcomes_agree = all(
        len({json.dumps(x["outcome"], sort_keys=True) for name in layouts(m, cores) for x in runs[(m, name)]}) == 1
        for m in args.uavs
    )
    result = {
        "machine": machine(),
        "rounds": args.rounds,
        "large_rounds": min(args.large_rounds, args.rounds),
        "k_max": args.k_max,
        "rtt_floor": rtt,
        "cpu_counted_per_process": True,
        "outcomes_agree_across_layouts": outcomes_agree,
        "layouts": rows,
    }
    publish(result, "layouts", render, args.out)
    return 0


def render(result: dict) -> str:
    lines = [
        "# Process layouts: UAV nodes per process",
        "",
        f"{result['machine']['cpus']} CPUs; medians of {result['rounds']} interleaved rounds "
        f"({result['large_rounds']} above 16 UAVs); the default "
        f"scenario with border starts, k_max {result['k_max']}. rclpy loopback RTT "
        f"{result['rtt_floor']['rtt_ms_median']:.3f} ms (median). Protocol floor: the lock-step exchange "
        "against null UAVs, a process each. Every layout flew the same mission (steps, detections, "
        f"credits) in every round: {'yes' if result['outcomes_agree_across_layouts'] else '**no**'} "
        "(a layout whose UAVs did not all connect in time flew without them: *every UAV flew* says which)."
        + (
            ""
            if result.get("cpu_counted_per_process", False)
            else " CPU of packed layouts not shown: this run counted a packed process's CPU once per node."
        ),
        "",
        "| UAVs | layout | processes | steps/s (median) | rounds | × process per UAV | CPU ms/step, all "
        "| protocol floor (steps/s) | every UAV flew | fastest | auto | target | met |",
        "|---:|---|---:|---:|---|---:|---:|---:|---|---|---|---:|---|",
    ]
    for r in result["layouts"]:
        target = "" if r["target_steps_per_s"] is None else f"≥ {r['target_steps_per_s']:g}"
        met = "" if r["meets_target"] is None or not r["fastest"] else ("yes" if r["meets_target"] else "**no**")
        rounds = ", ".join(f"{v:.0f}" for v in r["steps_per_s_rounds"])
        floor = "not measured" if r["protocol_floor_steps_per_s"] is None else f"{r['protocol_floor_steps_per_s']:.0f}"
        # Results written before the CPU was counted per process summed a packed process once per node.
        cpu_ok = result.get("cpu_counted_per_process", False) or r["uavs_per_process"] == 1
        cpu = f"{r['cpu_ms_per_step_median']:.1f}" if cpu_ok else "—"
        lines.append(
            f"| {r['uavs']} | {r['layout']} | {r['processes']} | {r['steps_per_s_median']:.1f} | {rounds} "
            f"| {r['over_process_per_uav']:.2f} | {cpu} "
            f"| {floor} | {'yes' if r['all_uavs_flew_every_round'] else '**no**'} "
            f"| {'yes' if r['fastest'] else ''} | {'yes' if r['auto'] else ''} "
            f"| {target} | {met} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
