"""Benchmark: what recording costs the lock-step (issue 15's target: at most 10 % slower at
4 UAVs).

The same search mission through ros2_ws/run_mission.sh, without and with ``--record BAG``
(a recorder process subscribing to every topic, the world publishing poses and markers every
step because it listens), and with ``--record BAG --record-dry-run``: the floor, a recorder
that takes every message and writes none, so what is left between the floor and the plain
run is the cost of taking the messages at all (rclpy's receive path, and the world's per-step
poses and markers), not of writing them. Run by run in turn with the order rotating, on one
machine in one run. The rate is the world's own (steps over the wall time of the steps,
start-up excluded), the same figure bench_lockstep.py reports. Each recorded bag's message
count and size, and the recorder's CPU per message (from its log), are reported beside it.

With --out DIR it writes DIR/recording.json and recording.md (the committed ones are in
tests/bench/results/). Run it as
`source ros2_ws/env.sh && python tests/bench/ros/bench_recording.py --out tests/bench/results`.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from uav_coop.bag.rosbag2 import read_info
from uav_coop.scenario import scenario_to_dict
from uav_coop_ros.domains import claim_domain

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_lockstep import team_scenario
from benchlib import REPO, add_out_argument, int_list, machine, positive, publish

WS = REPO / "ros2_ws"
TARGET_SLOWDOWN = 0.10  # at 4 UAVs
REPEATS = 7


RECORDER_CPU = re.compile(r"\(([0-9.]+) µs CPU per message\)")
KINDS = ("plain", "recorded", "floor")


def one_run(path: Path, out: Path, bag: Path | None, dry_run: bool = False) -> dict:
    cmd = [str(WS / "run_mission.sh"), "--scenario", str(path), "--out", str(out)]
    if bag is not None:
        cmd += ["--record", str(bag)] + (["--record-dry-run"] if dry_run else [])
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise RuntimeError(f"run_mission.sh failed:\n{proc.stderr[-2000:]}")
    timing = json.loads((out / "results.json").read_text())["timing"]
    row = {
        "steps": timing["steps"],
        "steps_per_s": timing["steps_per_s"],
        "world_cpu_ms_per_step": timing.get("cpu_ms_per_step", 0.0),
        "process_wall_s": round(time.perf_counter() - t0, 2),
    }
    if bag is not None:
        info = read_info(bag)
        row["bag_messages"] = info.message_count
        row["bag_topics"] = len(info.topics)
        row["bag_kib"] = round(sum((bag / f).stat().st_size for f in info.files) / 1024, 1)
        found = RECORDER_CPU.search((out / "logs" / "recorder.log").read_text())
        row["recorder_cpu_us_per_message"] = float(found.group(1)) if found else None
    return row


def compare(m: int, k_max: int, repeats: int) -> dict:
    runs: dict[str, list[dict]] = {k: [] for k in KINDS}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(yaml.safe_dump(scenario_to_dict(team_scenario(m, k_max))))
        for r in range(repeats):
            order = KINDS[r % 3 :] + KINDS[: r % 3]  # each kind first, second, third in turn
            for kind in order:
                tag = f"{r}-{kind}"
                bag = Path(tmp) / f"bag{tag}" if kind != "plain" else None
                runs[kind].append(one_run(path, Path(tmp) / f"out{tag}", bag, dry_run=kind == "floor"))
            print(
                f"{m} UAVs, round {r + 1}: "
                + ", ".join(f"{k} {runs[k][-1]['steps_per_s']:.1f}" for k in KINDS)
                + " steps/s",
                flush=True,
            )
    median = statistics.median
    plain, recorded, floor = runs["plain"], runs["recorded"], runs["floor"]
    row = {
        "uavs": m,
        "steps": plain[0]["steps"],
        "steps_per_s_runs": [x["steps_per_s"] for x in plain],
        "recorded_steps_per_s_runs": [x["steps_per_s"] for x in recorded],
        "floor_steps_per_s_runs": [x["steps_per_s"] for x in floor],
        "steps_per_s_median": median(x["steps_per_s"] for x in plain),
        "recorded_steps_per_s_median": median(x["steps_per_s"] for x in recorded),
        "floor_steps_per_s_median": median(x["steps_per_s"] for x in floor),
        "world_cpu_ms_per_step_median": median(x["world_cpu_ms_per_step"] for x in plain),
        "recorded_world_cpu_ms_per_step_median": median(x["world_cpu_ms_per_step"] for x in recorded),
        "recorder_cpu_us_per_message_median": median(x["recorder_cpu_us_per_message"] or 0.0 for x in recorded),
        "floor_recorder_cpu_us_per_message_median": median(x["recorder_cpu_us_per_message"] or 0.0 for x in floor),
        "bag_messages": recorded[0]["bag_messages"],
        "bag_topics": recorded[0]["bag_topics"],
        "bag_kib": recorded[0]["bag_kib"],
    }
    row["ratio"] = round(row["recorded_steps_per_s_median"] / row["steps_per_s_median"], 3)
    row["floor_ratio"] = round(row["floor_steps_per_s_median"] / row["steps_per_s_median"], 3)
    row["slowdown"] = round(1.0 - row["ratio"], 3)
    row["floor_slowdown"] = round(1.0 - row["floor_ratio"], 3)
    row["target_slowdown"] = TARGET_SLOWDOWN if m == 4 else None
    row["meets_target"] = None if m != 4 else row["slowdown"] <= TARGET_SLOWDOWN
    return row


def render(doc: dict) -> str:
    lines = [
        "# Recording overhead",
        "",
        f"{doc['machine']['cpus']} CPUs. The same search mission through run_mission.sh without `--record`, with "
        "it, and with `--record --record-dry-run` (the floor: a recorder that takes every message and writes "
        f"none), {doc['repeats']} runs each, in turn with the order rotating; medians of the world's own rate "
        f"(start-up excluded). Target: recording slows the lock-step by at most {TARGET_SLOWDOWN:.0%} at 4 UAVs.",
        "",
        "| UAVs | steps | steps/s without | recorded | slowdown | floor (dry run) | floor slowdown "
        "| world CPU ms/step | recorded | recorder µs CPU/message | floor | bag: messages | topics | KiB | met |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in doc["missions"]:
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        lines.append(
            f"| {r['uavs']} | {r['steps']} | {r['steps_per_s_median']:.1f} | {r['recorded_steps_per_s_median']:.1f} "
            f"| {r['slowdown']:.1%} | {r['floor_steps_per_s_median']:.1f} | {r['floor_slowdown']:.1%} "
            f"| {r['world_cpu_ms_per_step_median']:.2f} | {r['recorded_world_cpu_ms_per_step_median']:.2f} "
            f"| {r['recorder_cpu_us_per_message_median']:.0f} | {r['floor_recorder_cpu_us_per_message_median']:.0f} "
            f"| {r['bag_messages']} | {r['bag_topics']} | {r['bag_kib']:.0f} | {met} |"
        )
    lines.append("")
    for r in doc["missions"]:
        kinds = (("without", "steps_per_s_runs"), ("recorded", "recorded_steps_per_s_runs"))
        for kind, key in (*kinds, ("floor", "floor_steps_per_s_runs")):
            lines.append(f"- {r['uavs']} UAVs, {kind}: " + ", ".join(f"{x:.0f}" for x in r[key]) + " steps/s")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Prints its table; writes recording.json and recording.md only with --out.",
    )
    parser.add_argument("--uavs", type=int_list, default=[4], help="team sizes, comma-separated (default: 4)")
    parser.add_argument("--repeats", type=positive, default=REPEATS, help=f"runs of each kind (default: {REPEATS})")
    parser.add_argument("--k-max", type=positive, default=150, help="mission length limit in steps (default: 150)")
    add_out_argument(parser, "recording.json and recording.md")
    args = parser.parse_args(argv)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain, _lock = claim_domain()  # held until this process ends
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    rows = [compare(m, args.k_max, args.repeats) for m in args.uavs]
    doc = {"machine": machine(), "commit": head.stdout.strip(), "repeats": args.repeats, "missions": rows}
    publish(doc, "recording", render, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
