"""Benchmark of the ROS system's transit phase (issue: Pareto path planning): lock-step steps
per second of the ingress mission's transit with 4, 8 and 16 UAV processes (plus the world
and the ground station), started by ros2_ws/run_mission.sh exactly as a user would, beside
the search that follows in the same run. The teams are the built-in `ingress` scenario
with m UAVs taking off evenly along the west edge toward m ingress points at x = 30 (in
reverse order, so that their paths cross). No throughput target is set for the transit.

With --out DIR writes DIR/transit_lockstep.json and transit_lockstep.md (committed:
tests/bench/results). Run:
`source ros2_ws/env.sh && python tests/bench/ros/bench_transit_lockstep.py [--repeats N] [--out DIR]`.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from uav_coop.scenario import load_scenario, parse_scenario, scenario_to_dict

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import REPO, add_out_argument, int_list, machine, positive, publish

WS = REPO / "ros2_ws"
TEAMS = (4, 8, 16)


def team_scenario(m: int) -> dict:
    """The ingress with m UAVs (scenario-file form)."""
    doc = scenario_to_dict(load_scenario("ingress"))
    ys = [round(2 + k * 46 / (m - 1)) for k in range(m)]
    doc["vehicles"] = [{"start": [1, y], "heading": 0} for y in ys]
    doc["transit"]["goals"] = [[30, y] for y in reversed(ys)]
    doc["transit"]["lambdas"] = [round(1.0 / m, 6)] * m
    doc["name"] = f"ingress-{m}-uavs"
    parse_scenario(doc, "<bench>")  # valid, or the bench stops here
    return doc


def run(m: int, repeat: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scenario.yaml"
        path.write_text(yaml.safe_dump(team_scenario(m)))
        out = Path(tmp) / "out"
        proc = subprocess.run(
            [str(WS / "run_mission.sh"), "--scenario", str(path), "--out", str(out), "--timeout", "900"],
            capture_output=True,
            text=True,
            timeout=1200,
        )
        if proc.returncode != 0:
            raise SystemExit(f"run_mission.sh failed for {m} UAVs:\n{proc.stderr[-3000:]}")
        doc = json.loads((out / "results.json").read_text())
    transit = doc["transit"]
    return {
        "uavs": m,
        "repeat": repeat,
        "transit_steps": transit["steps"],
        "transit_steps_per_s": transit["timing"]["steps_per_s"],
        "transit_world_cpu_ms_per_step": transit["timing"]["cpu_ms_per_step"],
        "search_steps": doc["timing"]["steps"],
        "search_steps_per_s": doc["timing"]["steps_per_s"],
        "all_arrived": all(transit["arrived"]),
        "turn_violations": transit["turn_violations"],
        "popup_avoided": transit["popup"]["avoided"],
    }


def render(doc: dict) -> str:
    rows = doc["runs"]
    lines = [
        "# Transit lock-step (ROS system)",
        "",
        f"The ingress mission with m UAV processes, world and ground station on {doc['machine']['cpus']} cores, "
        "started by run_mission.sh; the search follows in the same run.",
        "",
        "| UAVs | runs | transit steps/s (median; runs) | search steps/s (median) | world CPU ms per transit step "
        "| transit steps | all arrived | turn violations | pop-up avoided |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for m in sorted({r["uavs"] for r in rows}):
        here = [r for r in rows if r["uavs"] == m]
        if not here:
            continue
        rates = sorted(r["transit_steps_per_s"] for r in here)
        lines.append(
            f"| {m} | {len(here)} | {statistics.median(rates):.1f} ({', '.join(f'{x:.0f}' for x in rates)}) "
            f"| {statistics.median(r['search_steps_per_s'] for r in here):.1f} "
            f"| {statistics.median(r['transit_world_cpu_ms_per_step'] for r in here):.2f} "
            f"| {here[0]['transit_steps']} | {sum(r['all_arrived'] for r in here)}/{len(here)} "
            f"| {sum(r['turn_violations'] for r in here)} | {sum(r['popup_avoided'] for r in here)}/{len(here)} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=positive, default=3, help="runs per team size (default 3)")
    parser.add_argument("--uavs", type=int_list, default=list(TEAMS), help="team sizes (default 4,8,16)")
    add_out_argument(parser, "transit_lockstep.json and transit_lockstep.md")
    args = parser.parse_args(argv)
    rows = []
    for repeat in range(args.repeats):  # interleaved: a slow spell of the machine hits every size
        for m in args.uavs:
            rows.append(run(m, repeat))
            print(f"{m} UAVs, run {repeat + 1}: transit {rows[-1]['transit_steps_per_s']} steps/s", flush=True)
    publish({"machine": machine(), "runs": rows}, "transit_lockstep", render, args.out)


if __name__ == "__main__":
    main()
