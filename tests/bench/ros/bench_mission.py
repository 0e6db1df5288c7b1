"""The main job as a user runs it: `ros2_ws/run_mission.sh` on the default scenario, once.

Keeps what the README shows: the mission's results.json, its transit.png and
trajectories.png, and whether the file equals the in-process run of the same scenario and
seed (compared whole, but for the timing keys). The mission is recorded (--record): the
bag's size, and whether it equals the in-process recording message for message
(uav_coop.bag.compare), are kept too, with one frame of its animation (animation_frame.png,
the README's), from a second run with --record. With --out DIR writes DIR/mission/ and DIR/mission.{json,md} (committed:
tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/ros/bench_mission.py [--scenario NAME] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import REPO, add_out_argument, machine, publish


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="ingress", help="scenario name or file (default: ingress)")
    parser.add_argument(
        "--frame-step", type=int, default=30, help="the search step of animation_frame.png (default: 30)"
    )
    add_out_argument(parser, "mission/ (results.json and the plots) and mission.json, mission.md")
    args = parser.parse_args(argv)
    from uav_coop.bag.compare import differences
    from uav_coop.bag.record import record_mission
    from uav_coop.bag.rosbag2 import read_info
    from uav_coop.cli.run import fly
    from uav_coop.scenario import load_scenario
    from uav_coop.sim.results import comparable
    from uav_coop.studies.animate import frames_from_bag, still

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(REPO / "ros2_ws" / "run_mission.sh"), "--scenario", args.scenario, "--out", tmp],
            capture_output=True,
            text=True,
            timeout=900,
        )
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"run_mission.sh failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
        doc = json.loads((Path(tmp) / "results.json").read_text())
        scenario = load_scenario(args.scenario)
        core, _ = fly(scenario, scenario.planner, dict(scenario.planner_options))
        same = comparable(doc) == core.mission_dict()
        # Recorded apart: a recorder costs the lock-step some of its rate (recording.md), and
        # the rates above are the mission's as a user runs it.
        recorded = subprocess.run(
            [
                str(REPO / "ros2_ws" / "run_mission.sh"),
                "--scenario",
                args.scenario,
                "--out",
                str(Path(tmp) / "rec"),
                "--record",
                str(Path(tmp) / "bag"),
            ],
            capture_output=True,
            text=True,
            timeout=900,
        )
        if recorded.returncode != 0:
            raise SystemExit(f"run_mission.sh --record failed ({recorded.returncode}):\n{recorded.stderr[-3000:]}")
        record_mission(scenario, Path(tmp) / "inproc", scenario.planner, dict(scenario.planner_options))
        bag_differences = differences(Path(tmp) / "bag", Path(tmp) / "inproc")
        info = read_info(Path(tmp) / "bag")
        bag = {
            "messages": info.message_count,
            "topics": len(info.topics),
            "kib": round(sum((info.path / f).stat().st_size for f in info.files) / 1024, 1),
            "equals_in_process_recording": not bag_differences,
            "differences": bag_differences,
        }
        if args.out is not None:
            target = args.out / "mission"
            target.mkdir(parents=True, exist_ok=True)
            for name in ("results.json", "transit.png", "trajectories.png"):
                if (Path(tmp) / name).exists():
                    shutil.copy(Path(tmp) / name, target / name)
            at = min(args.frame_step, doc["steps"])
            still(frames_from_bag(Path(tmp) / "bag", scenario), target / "animation_frame.png", at)
    summary: dict[str, Any] = {
        "machine": machine(),
        "scenario": args.scenario,
        "process_wall_s": round(wall, 2),
        "steps": doc["steps"],
        "steps_per_s": doc["timing"]["steps_per_s"],
        "transit_steps": (doc.get("transit") or {}).get("steps"),
        "transit_steps_per_s": ((doc.get("transit") or {}).get("timing") or {}).get("steps_per_s"),
        "equals_core": same,
        "bag": bag,
    }
    publish(summary, "mission", render, args.out)


def render(doc: dict[str, Any]) -> str:
    transit = (
        ""
        if doc["transit_steps"] is None
        else f"transit {doc['transit_steps']} steps at {doc['transit_steps_per_s']} steps/s, then "
    )
    return (
        "# The main job\n\n"
        f"`run_mission.sh --scenario {doc['scenario']}` on {doc['machine']['cpus']} cores: {transit}search "
        f"{doc['steps']} steps at {doc['steps_per_s']} steps/s; {doc['process_wall_s']} s in all with start-up. "
        f"Its results.json equals the in-process run's, compared whole but for the timing keys: "
        f"{'yes' if doc['equals_core'] else 'NO'}.\n\n"
        f"Recorded (`--record`): {doc['bag']['messages']} messages on {doc['bag']['topics']} topics, "
        f"{doc['bag']['kib']:.0f} KiB; the bag equals the in-process recording (`uavcoop run --record`) "
        f"message for message: {'yes' if doc['bag']['equals_in_process_recording'] else 'NO'}.\n"
    )


if __name__ == "__main__":
    main()
