"""Benchmark: what recording costs the lock-step (issue 15's target: at most 10 % slower at
4 UAVs).

The same search mission through ros2_ws/run_mission.sh, without and with ``--record BAG``
(a recorder process subscribing to every topic, the world publishing poses and markers every
step because it listens), run by run in turn with the order alternating, on one machine in
one run. The rate is the world's own (steps over the wall time of the steps, start-up
excluded), the same figure bench_lockstep.py reports. Each recorded bag's message count and
size is reported beside it.

With --out DIR it writes DIR/recording.json and recording.md (the committed ones are in
tests/bench/results/). Run it as
`source ros2_ws/env.sh && python tests/bench/ros/bench_recording.py --out tests/bench/results`.
"""

from __future__ import annotations

import argparse
import json
import os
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


def one_run(path: Path, out: Path, bag: Path | None) -> dict:
    cmd = [str(WS / "run_mission.sh"), "--scenario", str(path), "--out", str(out)]
    if bag is not None:
        cmd += ["--record", str(bag)]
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
    return row


def compare(m: int, k_max: int, repeats: int) -> dict:
    plain, recorded = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(yaml.safe_dump(scenario_to_dict(team_scenario(m, k_max))))
        for r in range(repeats):
            order = [(plain, False), (recorded, True)]
            for runs, record in order if r % 2 == 0 else order[::-1]:
                tag = f"{r}-{'rec' if record else 'plain'}"
                bag = Path(tmp) / f"bag{tag}" if record else None
                runs.append(one_run(path, Path(tmp) / f"out{tag}", bag))
            print(
                f"{m} UAVs, round {r + 1}: without {plain[-1]['steps_per_s']:.1f}, "
                f"recorded {recorded[-1]['steps_per_s']:.1f} steps/s",
                flush=True,
            )
    median = statistics.median
    row = {
        "uavs": m,
        "steps": plain[0]["steps"],
        "steps_per_s_runs": [x["steps_per_s"] for x in plain],
        "recorded_steps_per_s_runs": [x["steps_per_s"] for x in recorded],
        "steps_per_s_median": median(x["steps_per_s"] for x in plain),
        "recorded_steps_per_s_median": median(x["steps_per_s"] for x in recorded),
        "world_cpu_ms_per_step_median": median(x["world_cpu_ms_per_step"] for x in plain),
        "recorded_world_cpu_ms_per_step_median": median(x["world_cpu_ms_per_step"] for x in recorded),
        "bag_messages": recorded[0]["bag_messages"],
        "bag_topics": recorded[0]["bag_topics"],
        "bag_kib": recorded[0]["bag_kib"],
    }
    row["ratio"] = round(row["recorded_steps_per_s_median"] / row["steps_per_s_median"], 3)
    row["slowdown"] = round(1.0 - row["ratio"], 3)
    row["target_slowdown"] = TARGET_SLOWDOWN if m == 4 else None
    row["meets_target"] = None if m != 4 else row["slowdown"] <= TARGET_SLOWDOWN
    return row


def render(doc: dict) -> str:
    lines = [
        "# Recording overhead",
        "",
        f"{doc['machine']['cpus']} CPUs. The same search mission through run_mission.sh without and with "
        f"`--record BAG`, {doc['repeats']} runs each, in turn with the order alternating; medians of the world's "
        "own rate (start-up excluded). Target: recording slows the lock-step by at most "
        f"{TARGET_SLOWDOWN:.0%} at 4 UAVs.",
        "",
        "| UAVs | steps | steps/s without | runs | steps/s recorded | runs | ratio | slowdown | world CPU ms/step "
        "| recorded | bag: messages | topics | KiB | met |",
        "|---:|---:|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in doc["missions"]:
        runs = ", ".join(f"{x:.0f}" for x in r["steps_per_s_runs"])
        rec_runs = ", ".join(f"{x:.0f}" for x in r["recorded_steps_per_s_runs"])
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "no")
        lines.append(
            f"| {r['uavs']} | {r['steps']} | {r['steps_per_s_median']:.1f} | {runs} "
            f"| {r['recorded_steps_per_s_median']:.1f} | {rec_runs} | {r['ratio']:.3f} | {r['slowdown']:.1%} "
            f"| {r['world_cpu_ms_per_step_median']:.2f} | {r['recorded_world_cpu_ms_per_step_median']:.2f} "
            f"| {r['bag_messages']} | {r['bag_topics']} | {r['bag_kib']:.0f} | {met} |"
        )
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
