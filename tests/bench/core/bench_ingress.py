"""The ingress-then-search mission (issue: Pareto path planning; the judged-by mission) over
channel seeds: the built-in `ingress` scenario, whose UAV and ground links are lossy, flown
in process for each seed, and once as the ROS system (`run_mission.sh`) to time it and to
check that it flies the core's mission.

Per seed: did every UAV arrive, team survival, closest approach, turn-limit violations, the
pop-up's detection, replan and adoption steps (and whether the station's first plan packet
was lost on the way to some UAV: adoption later than the step after the replan), whether
it was avoided, and the search's steps.

With --out DIR writes DIR/ingress.{json,md} (committed: tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_ingress.py [--seeds N] [--no-ros] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

from uav_coop.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import REPO, add_out_argument, machine, positive, publish


def fly(seed: int) -> dict[str, Any]:
    from uav_coop.sim.runner import run_ingress

    result = run_ingress(replace(load_scenario("ingress"), seed=seed), with_bounds=False)
    transit = result.transit
    assert transit is not None
    popup = transit["popup"]
    replanned = popup["replanned_step"]
    adopted = popup["adopted_step"]
    return {
        "seed": seed,
        "all_arrived": all(transit["arrived"]),
        "transit_steps": transit["steps"],
        "team_survival": transit["team_survival"],
        "min_separation": transit["min_separation"],
        "turn_violations": transit["turn_violations"],
        "detected_step": popup["detected_step"],
        "replanned_step": replanned,
        "adopted_step": adopted,
        "first_plan_packet_lost": replanned is not None and any(a is None or a > replanned + 1 for a in adopted),
        "popup_avoided": popup["avoided"],
        "all_knew_after": None
        if any(a is None for a in popup["avoidance_latency_steps"])
        else max(popup["avoidance_latency_steps"]),
        "replan_ms": transit["timing"]["replan_ms"],
        "search_steps": result.steps,
        "all_found": result.all_found,
    }


def ros_run() -> dict[str, Any]:
    """One run_mission.sh on the default (ingress) scenario: its timing, and whether it
    equals the core's mission."""
    from uav_coop.sim.results import comparable
    from uav_coop.sim.runner import run_ingress

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(REPO / "ros2_ws" / "run_mission.sh"), "--out", tmp], capture_output=True, text=True, timeout=600
        )
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"run_mission.sh failed:\n{proc.stderr[-3000:]}")
        doc = json.loads((Path(tmp) / "results.json").read_text())
    same = comparable(doc) == run_ingress(load_scenario("ingress")).mission_dict()  # the whole file
    return {
        "process_wall_s": round(wall, 2),
        "transit_steps": doc["transit"]["steps"],
        "transit_steps_per_s": doc["transit"]["timing"]["steps_per_s"],
        "search_steps": doc["timing"]["steps"],
        "search_steps_per_s": doc["timing"]["steps_per_s"],
        "equals_core": same,
    }


def render(doc: dict[str, Any]) -> str:
    rows, ros, wall = doc["runs"], doc["ros"], doc["wall_s"]
    n = len(rows)

    def share(key: str) -> str:
        return f"{sum(bool(r[key]) for r in rows)}/{n}"

    delays = [a - r["replanned_step"] for r in rows if r["replanned_step"] is not None for a in r["adopted_step"]]
    knew = [r["all_knew_after"] for r in rows if r["all_knew_after"] is not None]
    lines = [
        "# Ingress then search",
        "",
        f"Built-in `ingress` scenario (UAV links 15 cells and the station's 40 cells, both with bursty loss, a "
        f"third on average); {n} channel seeds in {wall:.0f} s in process.",
        "",
        "| seeds | all arrived | all targets found | pop-up avoided | turn violations | first plan packet lost "
        "| team survival (mean, min) | closest approach (mean, min) | detection → replan steps (mean) "
        "| replan → adoption steps (mean, max) | detection → every UAV knows (steps, mean, max) "
        "| transit steps (mean) | search steps (mean) | replan ms (median) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        f"| {n} | {share('all_arrived')} | {share('all_found')} | {share('popup_avoided')} "
        f"| {sum(r['turn_violations'] for r in rows)} | {share('first_plan_packet_lost')} "
        f"| {statistics.fmean(r['team_survival'] for r in rows):.3f}, {min(r['team_survival'] for r in rows):.3f} "
        f"| {statistics.fmean(r['min_separation'] for r in rows):.2f}, {min(r['min_separation'] for r in rows):.2f} "
        f"| {statistics.fmean(r['replanned_step'] - r['detected_step'] for r in rows):.1f} "
        f"| {statistics.fmean(delays):.1f}, {max(delays)} "
        f"| {statistics.fmean(knew):.1f}, {max(knew)} "
        f"| {statistics.fmean(r['transit_steps'] for r in rows):.1f} "
        f"| {statistics.fmean(r['search_steps'] for r in rows):.1f} "
        f"| {statistics.median(r['replan_ms'] for r in rows):.1f} |",
    ]
    if ros is not None:
        lines += [
            "",
            "The ROS system (`run_mission.sh`, seed 0, world + ground station + 4 UAV processes on 2 cores): "
            f"transit {ros['transit_steps']} steps at {ros['transit_steps_per_s']} steps/s, search "
            f"{ros['search_steps']} steps at {ros['search_steps_per_s']} steps/s, {ros['process_wall_s']} s in "
            f"all with start-up; equals the core's mission bit for bit: {'yes' if ros['equals_core'] else 'NO'}.",
        ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=positive, default=20, help="channel seeds (default 20)")
    parser.add_argument("--workers", type=positive, default=2, help="worker processes (default 2)")
    parser.add_argument("--no-ros", action="store_true", help="skip the run_mission.sh run")
    add_out_argument(parser, "ingress.json and ingress.md")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(min(args.workers, args.seeds)) as pool:
        rows = list(pool.map(fly, range(args.seeds)))
    wall = time.perf_counter() - t0
    ros = None if args.no_ros else ros_run()  # alone: the ROS timing is not shared with the pool
    doc = {"machine": machine(), "wall_s": round(wall, 1), "ros": ros, "runs": rows}
    publish(doc, "ingress", render, args.out)


if __name__ == "__main__":
    main()
